"""DMControl task rewards, vectorised over planner rollouts (numpy re-implementations).

Each objective maps a batch of rollouts to the task's reward at the end of every control step,
as dm_control computes it (checked against `time_step.reward` by tests/oracles/test_mppi.py),
plus optional shaping that the planner needs where the true reward is sparse.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from dm_control.utils.rewards import tolerance


@dataclass
class Rollouts:
    """Rollout outputs sampled at the end of each control step: arrays of shape (K, T, ...)."""

    qpos: np.ndarray
    qvel: np.ndarray
    sensors: dict[str, np.ndarray]  # sensor name -> (K, T, dim), post-step values


def _walker(move_speed: float) -> Callable[[Rollouts], np.ndarray]:
    def reward(r: Rollouts) -> np.ndarray:
        # walker.xml: the torso sits at z = 1.3 + rootz and pitches by rooty (qpos 0 and 2).
        height, upright = 1.3 + r.qpos[..., 0], np.cos(r.qpos[..., 2])
        standing = tolerance(height, bounds=(1.2, float("inf")), margin=0.6)
        stand = (3 * standing + (1 + upright) / 2) / 4
        if move_speed == 0:
            return stand
        move = tolerance(r.sensors["torso_subtreelinvel"][..., 0], bounds=(move_speed, float("inf")),
                         margin=move_speed / 2, value_at_margin=0.5, sigmoid="linear")
        return stand * (5 * move + 1) / 6

    return reward


def _cheetah_run(r: Rollouts) -> np.ndarray:
    return tolerance(r.sensors["torso_subtreelinvel"][..., 0], bounds=(10, float("inf")),
                     margin=10, value_at_margin=0, sigmoid="linear")


def _finger_spin(r: Rollouts) -> np.ndarray:
    return (r.qvel[..., 2] <= -15).astype(np.float64)  # the spinner's hinge (qvel 2) faster than 15 rad/s


TASK_REWARDS: dict[str, Callable[[Rollouts], np.ndarray]] = {
    "cheetah_run": _cheetah_run,
    "walker_stand": _walker(0.0),
    "walker_walk": _walker(1.0),
    "finger_spin": _finger_spin,
}

# Shaping terms (planner only, never in the recorded reward), scaled by the preset's `shaping`.
SHAPING: dict[str, Callable[[Rollouts], np.ndarray]] = {
    # The spin reward is a threshold: reward spinning the hinge the right way before it is reached.
    "finger_spin": lambda r: np.clip(-r.qvel[..., 2], -40.0, 40.0) / 40.0,
}


def objective(task: str, shaping: float = 0.0) -> Callable[[Rollouts], np.ndarray]:
    if task not in TASK_REWARDS:
        raise ValueError(f"No planner objective for DMControl task '{task}'. "
                         f"Tasks with one: {', '.join(TASK_REWARDS)}.")
    reward, shape = TASK_REWARDS[task], SHAPING.get(task)
    if not shaping or shape is None:
        return reward
    return lambda r: reward(r) + shaping * shape(r)
