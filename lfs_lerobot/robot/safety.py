"""The safety layer every xArm command goes through, on the real arm and on the twin alike.

Pure functions of the measured end-effector position and the requested delta, so they are tested
directly: a step is clipped per axis to the maximum step (the smaller of `max_step` and what
`max_speed` allows in one control period), the target is clipped to the workspace box, and never
below the table plus a clearance. Non-finite actions or measured positions are refused (a fault,
not something to clip), and so is a measured position outside the box by more than one step: the
target would otherwise jump back into the box faster than the speed limit. Within one step of the
box (tracking error, an arm pressing on the table) the target goes back into the box in one step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfs_lerobot.presets import UserError


class SafetyError(UserError, RuntimeError):
    """A command or robot state that must stop the arm (the `lerobot` command prints it alone)."""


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
        numbers = [*self.workspace_min, *self.workspace_max, self.table_z, self.min_clearance,
                   self.max_step, self.max_speed, self.dt]
        if not np.all(np.isfinite(np.asarray(numbers, float))):
            raise ValueError(f"Safety limits must be finite numbers, got {self}.")
        if self.min_clearance < 0:
            raise ValueError(f"min_clearance must be >= 0 m above the table, got {self.min_clearance}.")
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


def _three_finite(values, what: str) -> np.ndarray:
    array = np.asarray(values, np.float64)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise SafetyError(
            f"Refusing {what} {array}: it must be 3 finite numbers (x, y, z); no command was sent."
        )
    return array


def clip_step(delta_m: np.ndarray, limits: SafetyLimits) -> np.ndarray:
    delta_m = _three_finite(delta_m, "end-effector step")
    return np.clip(delta_m, -limits.step_limit, limits.step_limit)


def allowed_box(limits: SafetyLimits) -> tuple[np.ndarray, np.ndarray]:
    """The box every target lies in: the workspace, its floor raised to table + clearance."""
    lo = np.array(limits.workspace_min, np.float64)
    lo[2] = max(lo[2], limits.floor)
    return lo, np.asarray(limits.workspace_max, np.float64)


def clip_to_workspace(target: np.ndarray, limits: SafetyLimits) -> np.ndarray:
    lo, hi = allowed_box(limits)
    return np.clip(np.asarray(target, np.float64), lo, hi)


def safe_target(
    current: np.ndarray, delta_units: np.ndarray, step_size: float, limits: SafetyLimits
) -> np.ndarray:
    """The end-effector position to command: measured position + clipped step, inside the workspace.

    Relative to the *measured* position, so a blocked arm (pressing on the table or an object) does
    not wind the target up beyond one step.
    """
    if not (np.isfinite(step_size) and step_size > 0):
        raise ValueError(f"step_size must be a positive number of metres, got {step_size}.")
    current = _three_finite(current, "the measured end-effector position")
    delta_units = _three_finite(delta_units, "end-effector action")
    lo, hi = allowed_box(limits)
    outside = float(np.max(np.maximum(lo - current, current - hi)))
    if outside > limits.step_limit:
        raise SafetyError(
            f"The measured end-effector position {current.round(4).tolist()} m is {outside:.3f} m outside "
            f"the allowed box {lo.tolist()}..{hi.tolist()} (more than one {limits.step_limit:.3f} m step); "
            "no command was sent. Jog it back inside (xArm Studio) or fix the workspace in the robot preset."
        )
    # Clipped in action units first, so a huge finite action cannot overflow to inf when scaled.
    units_limit = limits.step_limit / step_size
    step = np.clip(delta_units, -units_limit, units_limit) * step_size
    return clip_to_workspace(current + clip_step(step, limits), limits)
