"""A true-state reaching controller for DMControl reacher.

Analytic two-link inverse kinematics gives the joint angles that put the fingertip on the target;
a joint-space PD drives the arm there: a = clip(kp * (q_target - q) - kd * qvel). Low gains keep
the actions smooth, which is what makes its demonstrations clone. Joint-space control, unlike a
Jacobian-transpose PD on the fingertip, does not saturate into limit cycles near the base.
The measured comparisons: docs/oracles.md.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class ReacherIkOracle:
    version = "1"

    def __init__(self, kp: float = 3.0, kd: float = 0.3):
        self.kp, self.kd = float(kp), float(kd)

    def describe(self) -> dict[str, Any]:
        return {"kind": "reacher_ik", "version": self.version, "kp": self.kp, "kd": self.kd,
                "sha256": None}

    def reset(self, env) -> None:
        pass

    def act(self, env) -> np.ndarray:
        physics = env.physics
        q, qvel = physics.data.qpos, physics.data.qvel
        q_target = joint_target(physics, q)
        return np.clip(self.kp * (q_target - q) - self.kd * qvel, -1.0, 1.0).astype(np.float32)


def joint_target(physics, q: np.ndarray) -> np.ndarray:
    """Shoulder and wrist angles that put the fingertip on the target, the wrist bent as in `q`.

    Keeping the wrist's bend (elbow-up or -down, the sign of its angle) makes the target a simple
    function of the state, which clones better than choosing the nearer of the two solutions.
    """
    upper = physics.named.model.body_pos["hand", 0]  # shoulder -> wrist
    lower = physics.named.model.body_pos["finger", 0]  # wrist -> fingertip
    x, y = physics.named.data.geom_xpos["target", :2] - physics.named.data.xpos["arm", :2]
    cos_wrist = np.clip((x * x + y * y - upper**2 - lower**2) / (2 * upper * lower), -1.0, 1.0)
    wrist = np.arccos(cos_wrist) * (1.0 if q[1] >= 0 else -1.0)
    shoulder = np.arctan2(y, x) - np.arctan2(lower * np.sin(wrist), upper + lower * np.cos(wrist))
    shoulder = q[0] + (shoulder - q[0] + np.pi) % (2 * np.pi) - np.pi  # the shoulder is unlimited
    return np.array([shoulder, wrist])
