"""One feature definition: LeRobot's keyboard_ee and gamepad drive our robots unchanged."""

from types import SimpleNamespace

import numpy as np
import pytest
from lerobot.teleoperators.gamepad.configuration_gamepad import GamepadTeleopConfig
from lerobot.teleoperators.keyboard.configuration_keyboard import KeyboardEndEffectorTeleopConfig
from lerobot.teleoperators.keyboard.teleop_keyboard import KeyboardEndEffectorTeleop
from lerobot.utils.feature_utils import hw_to_dataset_features

from lfs_lerobot.robot.configuration_xarm import XarmConfig, XarmSimConfig
from lfs_lerobot.robot.features import action_deltas, gripper_command, square_image
from lfs_lerobot.robot.sim.robot import XarmSim
from lfs_lerobot.robot.xarm import Xarm


@pytest.mark.parametrize("task", ["reach", "pick"])
def test_keyboard_ee_action_keys_cover_both_robots_action_features(task):
    # keyboard_ee's own action_features (its constructor needs pynput and a desktop session).
    probe = SimpleNamespace(config=KeyboardEndEffectorTeleopConfig())
    keyboard_keys = set(KeyboardEndEffectorTeleop.action_features.fget(probe)["names"])
    assert GamepadTeleopConfig().use_gripper  # gamepad emits the same four keys with its gripper on
    for robot in (Xarm(XarmConfig(task=task, ip="127.0.0.1")), XarmSim(XarmSimConfig(task=task))):
        assert set(robot.action_features) <= keyboard_keys
        assert all(t is float for t in robot.action_features.values())
    # What lerobot-record makes of them: action names in order, the state, the camera.
    features = hw_to_dataset_features(robot.action_features, "action")
    expected = ["delta_x", "delta_y", "delta_z"] + (["gripper"] if task == "pick" else [])
    assert features["action"]["names"] == expected
    obs = hw_to_dataset_features(robot.observation_features, "observation")
    assert obs["observation.state"]["names"] == ["ee_x", "ee_y", "ee_z", "gripper_pos"]
    assert obs["observation.images.front"]["shape"] == (256, 256, 3)


def test_keyboard_ee_int_values_and_gripper_convention():
    # keyboard_ee emits ints (-1/0/1) and gripper 0 close / 1 stay / 2 open.
    delta, gripper = action_deltas({"delta_x": 1, "delta_y": -1, "delta_z": 0, "gripper": 2}, "pick")
    np.testing.assert_array_equal(delta, [1.0, -1.0, 0.0])
    assert [gripper_command(v) for v in (0, 1, 2, 0.3, 1.7)] == ["close", "stay", "open", "close", "open"]
    assert action_deltas({"delta_x": 0, "delta_y": 0, "delta_z": 1}, "reach")[1] is None


def test_missing_action_keys_are_named():
    with pytest.raises(KeyError, match="missing gripper"):
        action_deltas({"delta_x": 0, "delta_y": 0, "delta_z": 0}, "pick")


def test_camera_frames_become_centered_squares():
    frame = np.zeros((48, 64, 3), np.uint8)
    frame[:, 8:56] = 255  # the central 48x48 square
    out = square_image(frame, 24)
    assert out.shape == (24, 24, 3) and out.dtype == np.uint8 and out.min() == 255
