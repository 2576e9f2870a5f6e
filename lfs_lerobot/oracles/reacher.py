"""A true-state reaching controller for DMControl reacher.

Jacobian-transpose operational-space PD: a = clip(kp * J^T (target - finger) - kd * qvel).
It is smooth and deterministic, which makes its demonstrations easy to clone.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np


class ReacherJacobianOracle:
    version = "1"

    def __init__(self, kp: float = 200.0, kd: float = 0.3):
        self.kp, self.kd = float(kp), float(kd)
        self._jacp: np.ndarray | None = None

    def describe(self) -> dict[str, Any]:
        return {"kind": "reacher_jacobian", "version": self.version, "kp": self.kp, "kd": self.kd,
                "sha256": None}

    def reset(self, env) -> None:
        self._jacp = np.zeros((3, env.physics.model.nv))

    def act(self, env) -> np.ndarray:
        model, data = env.physics.model.ptr, env.physics.data.ptr
        finger = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "finger")
        target = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "target")
        error = data.geom_xpos[target, :2] - data.geom_xpos[finger, :2]
        mujoco.mj_jacGeom(model, data, self._jacp, None, finger)
        action = self.kp * self._jacp[:2].T @ error - self.kd * data.qvel
        return np.clip(action, -1.0, 1.0).astype(np.float32)
