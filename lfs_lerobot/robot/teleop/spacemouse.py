"""`spacemouse`: a 3Dconnexion SpaceMouse, with the action keys of LeRobot's keyboard_ee and gamepad.

Translations give delta_x/y/z in [-1, 1]; the left button closes the gripper (0), the right one
opens it (2), neither keeps it (1). pyspacemouse is imported on connect only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfs_lerobot.robot.features import DELTA_KEYS, GRIPPER_CLOSE, GRIPPER_KEY, GRIPPER_OPEN, GRIPPER_STAY
from lfs_lerobot.robot.teleop.base import EndEffectorTeleop
from lfs_lerobot.robot.teleop.configuration_teleop import SpaceMouseConfig

MISSING_SDK = (
    "The spacemouse teleoperator needs pyspacemouse (and the hidapi system library): "
    "pip install 'lerobot_policy_lfs[spacemouse]' (or pip install pyspacemouse), then "
    "sudo apt-get install libhidapi-dev and allow your user to read /dev/hidraw* (see "
    "pyspacemouse's README). Or use teleop=keyboard_ee / gamepad."
)


def spacemouse_action(state: Any, config: SpaceMouseConfig) -> dict[str, float]:
    """A pyspacemouse state (x, y, z in [-1, 1], buttons) -> the action dict."""
    axes = np.array([state.x, state.y, state.z], np.float64) * np.asarray(config.signs, np.float64)
    axes[np.abs(axes) < config.deadzone] = 0.0
    delta = np.clip(config.gain * axes, -1.0, 1.0)
    buttons = list(getattr(state, "buttons", []) or [])
    gripper = GRIPPER_STAY
    if buttons[:1] == [1]:
        gripper = GRIPPER_CLOSE
    elif len(buttons) > 1 and buttons[1] == 1:
        gripper = GRIPPER_OPEN
    return {**dict(zip(DELTA_KEYS, map(float, delta), strict=True)), GRIPPER_KEY: float(gripper)}


class SpaceMouse(EndEffectorTeleop):
    config_class = SpaceMouseConfig
    name = "spacemouse"

    def __init__(self, config: SpaceMouseConfig):
        super().__init__(config)
        self.config = config
        self.device = None

    @property
    def is_connected(self) -> bool:
        return self.device is not None

    def connect(self, calibrate: bool = True) -> None:
        try:
            import pyspacemouse  # deferred: the optional SpaceMouse library (extra `spacemouse`)
        except ImportError as error:
            raise ImportError(MISSING_SDK) from error
        device = pyspacemouse.open(device=self.config.device) if self.config.device else pyspacemouse.open()
        if not device:
            raise ConnectionError(
                "No SpaceMouse found: plug it in, check the /dev/hidraw* permissions "
                "(pyspacemouse's README) and that no other program holds it."
            )
        self.device = device

    def get_action(self) -> dict[str, Any]:
        if self.device is None:
            raise RuntimeError("spacemouse is not connected; call connect() first.")
        return spacemouse_action(self.device.read(), self.config)

    def disconnect(self) -> None:
        if self.device is not None:
            self.device.close()
            self.device = None
