"""Frames per second of our envs' rendering vs the simulators' own rendering paths, in one run.

    .venv/bin/python bench/render_throughput.py [--size 256] [--frames 200]

For each task, on the same simulator state: (a) our env's `render_cameras()` (what collection and
evaluation use), (b) the library's own path for the same camera and size: dm_control's
`physics.render(h, w, camera_id)` for DMControl, gymnasium's `MujocoRenderer.render("rgb_array")`
(what gymnasium-robotics' `env.render()` calls) for Adroit. The two are timed alternately, frame by
frame, so load changes on the machine hit both alike; the physics advances between frames (untimed).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")


def timed(render) -> tuple[float, np.ndarray]:
    start = time.perf_counter()
    frame = render()
    return time.perf_counter() - start, frame


def compare(ours, theirs, advance, frames: int) -> tuple[float, float, float]:
    """fps of each and the fraction of frames that are pixel-identical."""
    ours(), theirs()  # warm-up: contexts and buffers
    seconds, same = np.zeros(2), 0
    for _ in range(frames):
        advance()
        (t_ours, a), (t_theirs, b) = timed(ours), timed(theirs)
        seconds += (t_ours, t_theirs)
        same += np.array_equal(a, b)
    return frames / seconds[0], frames / seconds[1], same / frames


def dmc_row(task: str, camera: str, size: int, frames: int) -> tuple:
    from lfs_lerobot.envs.dmc import DmcEnv

    env = DmcEnv(task, cameras=(camera,), image_size=size)
    env.reset(seed=0)
    zeros = np.zeros(env.action_space.shape)
    return (f"dmc {task}", "dm_control physics.render", *compare(
        lambda: env.render_cameras()[camera], lambda: env.physics.render(size, size, camera_id=camera),
        lambda: env._env.step(zeros), frames))


def adroit_row(task: str, camera: str, size: int, frames: int) -> tuple:
    from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

    from lfs_lerobot.envs.adroit import AdroitEnv

    env = AdroitEnv(task, cameras=(camera,), image_size=size)
    env.reset(seed=0)
    reference = MujocoRenderer(env.model, env.data, width=size, height=size, camera_name=camera)
    zeros = np.zeros(env.action_space.shape)
    return (f"adroit {task}", "gymnasium MujocoRenderer", *compare(
        lambda: env.render_cameras()[camera], lambda: reference.render("rgb_array"),
        lambda: env._env.step(zeros), frames))


TASKS = [(dmc_row, "reacher_easy", "fixed"), (dmc_row, "cheetah_run", "side"),
         (dmc_row, "walker_walk", "side"), (dmc_row, "finger_spin", "cam0"),
         (adroit_row, "pen", "vil_camera"), (adroit_row, "relocate", "vil_camera")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--frames", type=int, default=200)
    args = parser.parse_args()
    # One fresh process per task, like one collection worker (GL contexts of different tasks never mix).
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=context, max_tasks_per_child=1) as pool:
        rows = [pool.submit(row, task, camera, args.size, args.frames).result()
                for row, task, camera in TASKS]
    print(f"\nRendering {args.size}x{args.size} RGB, one camera, {args.frames} frames per path, "
          f"MUJOCO_GL={os.environ['MUJOCO_GL']}\n")
    print("| task | reference path | ours (fps) | reference (fps) | ours / reference | identical frames |")
    print("|---|---|---|---|---|---|")
    for task, ref, ours, theirs, same in rows:
        print(f"| {task} | {ref} | {ours:.1f} | {theirs:.1f} | {ours / theirs:.2f} | {100 * same:.0f}% |")


if __name__ == "__main__":
    main()
