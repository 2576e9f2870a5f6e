"""What starting worker processes costs: a tiny collection with 1 and 2 workers, and a tiny evaluation
env with 1 env and 2 asynchronous ones, side by side.

    .venv/bin/python bench/worker_start.py [--runs 2]

Collects 2 episodes of 12 steps (32 px reacher, tests/support.py's plan) with `workers=1` (in the
process) and `workers=2` (workers forked from the forkserver, lfs_lerobot/workers.py); builds LeRobot's
vector env of the same reacher with 1 env and with 2 (AsyncVectorEnv, the same forkserver), resets it
and steps it 12 times. Each case runs in a fresh process, alternating, twice there: the first is what
`lerobot collect` or a study's first evaluation pays (the forkserver starts), the second what a later
one in the same process pays. The rollouts themselves take about a second, so the differences are the
start-up that lfs_lerobot/estimate.py's `worker_start_s` and `env_start_s` hold.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
os.environ.setdefault("MUJOCO_GL", "egl")


def collect_s(workers: int, folder: Path) -> float:
    from support import reacher_plan

    from lfs_lerobot.collect import collect

    root = folder / f"reacher-{workers}"
    shutil.rmtree(root, ignore_errors=True)
    start = time.perf_counter()
    collect(reacher_plan(root, episodes=2, workers=workers))
    return time.perf_counter() - start


def env_s(envs: int) -> float:
    import draccus
    from lerobot.envs.configs import EnvConfig
    from lerobot.envs.factory import make_env
    from support import reacher_plan

    config = draccus.decode(EnvConfig, dict(reacher_plan(None).env))
    start = time.perf_counter()
    made = make_env(config, n_envs=envs, use_async_envs=envs > 1)
    ((vector,),) = (tasks.values() for tasks in made.values())
    vector.reset(seed=[0] * envs)
    for _ in range(12):
        vector.step(vector.action_space.sample())
    vector.close()
    return time.perf_counter() - start


def measure(kind: str, n: int, path: str) -> list[float]:
    """In this (fresh) process, its imports done first: the cold start, then the same again (the
    forkserver running: what a study's later runs pay). `path` "before": the workers as they started
    before lfs_lerobot/workers.py (a spawned pool; LeRobot's forkserver importing only the main module)."""
    import multiprocessing

    from lfs_lerobot import collect
    from lfs_lerobot.plugin import register_all
    from lfs_lerobot.workers import forkserver_context

    register_all()
    folder = Path(tempfile.mkdtemp(prefix="bench-worker-start-"))
    if path == "before":
        collect.forkserver_context = lambda: multiprocessing.get_context("spawn")
    elif kind == "evaluation" and n > 1:
        forkserver_context()  # as lfs_lerobot.evaluation.Evaluator does
    times = [collect_s(n, folder) if kind == "collect" else env_s(n) for _ in range(2)]
    shutil.rmtree(folder)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--one", nargs=3, metavar=("KIND", "N", "PATH"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(args.one[0], int(args.one[1]), args.one[2])))
        return
    # one process alone starts no workers: the same on either path
    cases = [(kind, n, path) for path in ("before", "now") for kind in ("collect", "evaluation")
             for n in (1, 2) if n > 1 or path == "now"]
    times: dict[tuple, list[list[float]]] = {}
    for _ in range(args.runs):  # alternating, each in a fresh process
        for case in cases:
            done = subprocess.run([sys.executable, __file__, "--one", *map(str, case)], capture_output=True,
                                  text=True, check=True)
            times.setdefault(case, []).append(json.loads(done.stdout.strip().splitlines()[-1]))
    median = {case: [statistics.median(run[i] for run in runs) for i in (0, 1)]
              for case, runs in times.items()}
    for (kind, n, path), runs in times.items():
        print(f"{kind}, {n} process(es), {path}: first {', '.join(f'{run[0]:.1f}' for run in runs)} s, again "
              f"{', '.join(f'{run[1]:.1f}' for run in runs)} s")
    for kind in ("collect", "evaluation"):
        alone = median[kind, 1, "now"]
        start = {path: [median[kind, 2, path][i] - alone[i] for i in (0, 1)] for path in ("before", "now")}
        print(f"{kind}: 2 workers' start-up {start['before'][0]:.1f} s before, {start['now'][0]:.1f} s now "
              f"in a fresh process; {start['before'][1]:.1f} s before, {start['now'][1]:.1f} s now again")


if __name__ == "__main__":
    main()
