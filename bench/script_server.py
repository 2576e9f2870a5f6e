"""A tiny `lerobot train` started as a subprocess and forked from the warm script server, side by side.

    .venv/bin/python bench/script_server.py [--runs 3]

Collects a 2-episode, 32 px reacher dataset (tests/support.py's) into a temporary folder, then runs the
same `lerobot train` (4 steps of batch 4, one evaluation episode) `--runs` times through each path,
alternating, in this one process, and prints each run's wall time and the medians. The server's first
run includes its start and LeRobot's import; so do the subprocess's every run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    runs = parser.parse_args().runs
    from support import reacher_plan

    from lfs_lerobot import lerobot_scripts
    from lfs_lerobot.cli import main as lerobot
    from lfs_lerobot.collect import collect

    folder = Path(tempfile.mkdtemp(prefix="bench-script-server-"))
    data = collect(reacher_plan(folder / "reacher"))
    times: dict[str, list[float]] = {"subprocess": [], "server": []}
    for i in range(runs):
        for mode in times:
            lerobot_scripts.use_script_server(mode == "server")
            start = time.perf_counter()
            code = lerobot(["train", "policy=lfs_aug", "dataset=dmc_reacher_easy", f"root={data}", "steps=4",
                            "batch_size=4", "num_workers=0", f"output_dir={folder / f'{mode}{i}'}",
                            "eval_episodes=1", "device=cpu", "protocol=final"])
            assert code == 0
            times[mode].append(time.perf_counter() - start)
    for mode, values in times.items():
        listed = ", ".join(f"{v:.1f}" for v in values)
        print(f"{mode}: {listed} s (median {statistics.median(values):.1f})")
    warm = statistics.median(times["server"][1:] or times["server"])
    print(f"subprocess / warm server: {statistics.median(times['subprocess']) / warm:.2f}x")


if __name__ == "__main__":
    main()
