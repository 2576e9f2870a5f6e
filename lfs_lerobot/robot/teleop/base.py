"""What every end-effector teleoperator here shares: keyboard_ee/gamepad's action keys, no feedback."""

from __future__ import annotations

from typing import Any

from lerobot.teleoperators.teleoperator import Teleoperator

from lfs_lerobot.robot.features import DELTA_KEYS, GRIPPER_KEY


class EndEffectorTeleop(Teleoperator):
    """`delta_x, delta_y, delta_z, gripper` out, nothing in, nothing to calibrate."""

    @property
    def action_features(self) -> dict:
        return dict.fromkeys((*DELTA_KEYS, GRIPPER_KEY), float)

    @property
    def feedback_features(self) -> dict:
        return {}

    @property
    def is_calibrated(self) -> bool:
        return True

    def calibrate(self) -> None:
        pass

    def configure(self) -> None:
        pass

    def send_feedback(self, feedback: dict[str, Any]) -> None:
        pass
