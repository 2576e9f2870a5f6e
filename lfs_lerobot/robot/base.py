"""What the real arm and its twin share as LeRobot Robots: one feature definition, no calibration."""

from __future__ import annotations

from lerobot.robots.robot import Robot

from lfs_lerobot.robot.features import action_features, observation_features


class XarmRobotBase(Robot):
    """Features from the config's task, camera name and image size (lfs_lerobot/robot/features.py)."""

    @property
    def observation_features(self) -> dict:
        return observation_features(self.config.camera_name, self.config.image_size)

    @property
    def action_features(self) -> dict:
        return action_features(self.config.task)

    @property
    def is_calibrated(self) -> bool:
        return True  # the arm's controller holds its own calibration; the twin needs none

    def calibrate(self) -> None:
        pass
