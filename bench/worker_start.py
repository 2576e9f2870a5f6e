"""What starting worker processes costs: a tiny collection with 1 and 2 workers, and a tiny evaluation
env with 1 env and 2 asynchronous ones, side by side.

    .venv/bin/python bench/worker_start.py [--runs 2]

Collects 2 episodes of 12 steps (32 px reacher, tests/support.py's plan) with `workers=1` (in this
process) and `workers=2` (spawned workers), alternating; then builds LeRobot's vector env of the same
reacher with 1 env and with 2 (AsyncVectorEnv, forkserver workers), resets it and steps it 12 times,
alternating. The rollouts themselves take about a second, so the differences are the start-up that
lfs_lerobot/estimate.py's `worker_start_s` and `env_start_s` hold.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2)
    runs = parser.parse_args().runs
    from lfs_lerobot.plugin import register_all

    register_all()
    folder = Path(tempfile.mkdtemp(prefix="bench-worker-start-"))
    times: dict[str, list[float]] = {}
    for _ in range(runs):
        for workers in (1, 2):
            times.setdefault(f"collect, {workers} worker(s)", []).append(collect_s(workers, folder))
        for envs in (1, 2):
            times.setdefault(f"evaluation env, {envs} env(s)", []).append(env_s(envs))
    shutil.rmtree(folder)
    median = {name: statistics.median(values) for name, values in times.items()}
    for name, values in times.items():
        print(f"{name}: {', '.join(f'{v:.1f}' for v in values)} s (median {median[name]:.1f})")
    collect_start = median["collect, 2 worker(s)"] - median["collect, 1 worker(s)"]
    env_start = median["evaluation env, 2 env(s)"] - median["evaluation env, 1 env(s)"]
    print(f"collection workers' start-up: {collect_start:.1f} s; evaluation envs': {env_start:.1f} s")


if __name__ == "__main__":
    main()
