"""The safety layer every xArm command goes through, on the real arm and on the twin alike.

Pure functions of the measured end-effector position and the requested delta, so they are tested
directly: a step is clipped per axis to the maximum step (the smaller of `max_step` and what
`max_speed` allows in one control period), the target is clipped to the workspace box, and never
below the table plus a clearance. Non-finite actions are refused (a fault, not something to clip).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class SafetyError(RuntimeError):
    """A command or robot state that must stop the arm."""


@dataclass(frozen=True)
class SafetyLimits:
    workspace_min: tuple[float, float, float]  # m, robot base frame
    workspace_max: tuple[float, float, float]
    table_z: float  # m: the table surface in the base frame
    min_clearance: float  # m: the end-effector never goes below table_z + min_clearance
    max_step: float  # m per command, per axis
    max_speed: float  # m/s, per axis
    dt: float  # s per command (1 / fps)

    def __post_init__(self):
        lo, hi = np.asarray(self.workspace_min, float), np.asarray(self.workspace_max, float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(lo < hi):
            raise ValueError(
                f"workspace_min {list(lo)} must be below workspace_max {list(hi)} on every axis "
                "(x, y, z in metres)."
            )
        if hi[2] <= self.table_z + self.min_clearance:
            raise ValueError(
                f"workspace_max z {hi[2]} is not above table_z + min_clearance "
                f"({self.table_z + self.min_clearance}): the arm would have no room."
            )
        for name in ("max_step", "max_speed", "dt"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}.")

    @property
    def step_limit(self) -> float:
        return min(self.max_step, self.max_speed * self.dt)

    @property
    def floor(self) -> float:
        return self.table_z + self.min_clearance


def clip_step(delta_m: np.ndarray, limits: SafetyLimits) -> np.ndarray:
    delta_m = np.asarray(delta_m, np.float64)
    if delta_m.shape != (3,) or not np.all(np.isfinite(delta_m)):
        raise SafetyError(f"Refusing end-effector step {delta_m}: it must be 3 finite numbers.")
    return np.clip(delta_m, -limits.step_limit, limits.step_limit)


def clip_to_workspace(target: np.ndarray, limits: SafetyLimits) -> np.ndarray:
    lo = np.array(limits.workspace_min, np.float64)
    lo[2] = max(lo[2], limits.floor)
    return np.clip(np.asarray(target, np.float64), lo, np.asarray(limits.workspace_max, np.float64))


def safe_target(
    current: np.ndarray, delta_units: np.ndarray, step_size: float, limits: SafetyLimits
) -> np.ndarray:
    """The end-effector position to command: measured position + clipped step, inside the workspace.

    Relative to the *measured* position, so a blocked arm (pressing on the table or an object) does
    not wind the target up beyond one step.
    """
    current = np.asarray(current, np.float64)
    if not np.all(np.isfinite(current)):
        raise SafetyError(f"The measured end-effector position {current} is not finite.")
    return clip_to_workspace(
        current + clip_step(np.asarray(delta_units, np.float64) * step_size, limits), limits
    )
