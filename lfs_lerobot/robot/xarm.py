"""`xarm`: the real UFACTORY xArm 7 as a LeRobot Robot, over xarm-python-sdk's `XArmAPI`.

Every SDK call goes through `_call`, which checks its return code and then the controller's
error and warning codes: an error code or a failed call stops the arm (`emergency_stop`) and raises
`XarmFault`; so does a lost connection (the SDK's calls fail with `connected` false, or raise an
OSError); a warning is logged once. Any other failure inside a command or the move home, and Ctrl-C,
also stop the arm before the exception propagates; `disconnect` stops it too. Commands go through the shared
safety layer (`safety.py`). The SDK speaks mm and degrees; everything here is metres.
"""

from __future__ import annotations

import functools
import logging
from typing import Any

import numpy as np
from lerobot.cameras.utils import make_cameras_from_configs

from lfs_lerobot.presets import UserError
from lfs_lerobot.robot.base import XarmRobotBase
from lfs_lerobot.robot.configuration_xarm import XarmConfig
from lfs_lerobot.robot.features import (
    DELTA_KEYS,
    action_deltas,
    gripper_command,
    square_image,
)
from lfs_lerobot.robot.safety import safe_target

logger = logging.getLogger(__name__)

MISSING_SDK = (
    "The xarm robot needs UFACTORY's SDK, which did not import: pip install xarm-python-sdk "
    "(a dependency of lerobot_policy_lfs: `pip install -e .` in this repository installs it)."
)


class XarmFault(UserError, RuntimeError):  # noqa: N818  (the arm's own word: a fault the controller reports)
    """The arm reported an error, an SDK call failed or the connection was lost; the arm has been told to
    stop. The `lerobot` command prints the message alone (exit code 2)."""


def make_xarm_api(ip: str):
    """The SDK boundary (tests replace this function with a fake)."""
    try:
        from xarm.wrapper import XArmAPI  # deferred: the arm's SDK, only when it connects
    except ImportError as error:
        raise ImportError(MISSING_SDK) from error
    return XArmAPI(ip, is_radian=False)


def _stops_on_failure(method):
    """Stop the arm on any exception (Ctrl-C included) raised by a command, then re-raise it."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except BaseException:
            self.stop()
            raise

    return wrapper


class Xarm(XarmRobotBase):
    config_class = XarmConfig
    name = "xarm"

    def __init__(self, config: XarmConfig):
        super().__init__(config)
        self.config = config
        self.limits = config.safety_limits()
        self.cameras = make_cameras_from_configs(config.cameras)
        self.arm = None
        self._warned: set[int] = set()
        self._gripper_closed: bool | None = None

    @property
    def is_connected(self) -> bool:
        return self.arm is not None and bool(getattr(self.arm, "connected", False))

    # ------------------------------------------------------------------ SDK calls and faults

    def _call(self, name: str, *args, **kwargs) -> Any:
        try:
            result = getattr(self.arm, name)(*args, **kwargs)
        except OSError as error:  # the socket under the SDK broke
            self._lost(f"{name} raised {type(error).__name__}: {error}")
        code, value = (result[0], result[1]) if isinstance(result, tuple | list) else (result, None)
        if code != 0:
            if not self.is_connected:
                self._lost(f"{name} returned code {code}")
            self._fault(f"xArm SDK call {name} failed with code {code}")
        self._check_codes(name)
        return value

    def _check_codes(self, after: str) -> None:
        error, warn = int(self.arm.error_code or 0), int(self.arm.warn_code or 0)
        if error:
            self._fault(f"the xArm reported error code {error} (after {after})")
        if warn and warn not in self._warned:
            self._warned.add(warn)
            logger.warning(
                "The xArm reports warning code %d (after %s); see UFACTORY's warning-code table.", warn, after
            )

    def _fault(self, what: str) -> None:
        self.stop()
        raise XarmFault(
            f"Stopped the arm: {what}. Look the code up in UFACTORY's error-code table (xArm "
            "Studio shows it too), remove the cause, then reconnect; connect() clears the error."
        )

    def _lost(self, what: str) -> None:
        self.stop()
        raise XarmFault(
            f"Lost the connection to the xArm at {self.config.ip} ({what}); a stop was sent, but it may "
            "not have arrived: check the arm, the cable and that the controller is on, then run the "
            "command again."
        )

    def stop(self) -> None:
        """Stop all motion now (best effort: also called while handling another failure)."""
        if self.arm is None:
            return
        try:
            self.arm.emergency_stop()
        except Exception:  # noqa: BLE001 - already failing; the original error matters more
            logger.exception("emergency_stop failed")

    # ------------------------------------------------------------------ connect / configure

    @_stops_on_failure
    def connect(self, calibrate: bool = True) -> None:
        cfg = self.config
        if not cfg.ip:
            raise ValueError(
                "The xarm robot needs the controller's IP: set ip: in the robot preset "
                "(robot_cfg/xarm7.yaml) or pass --robot.ip=192.168.1.x."
            )
        if not self.cameras:
            raise ValueError(
                f"The xarm robot needs one camera named '{cfg.camera_name}' (cameras: in the robot "
                "preset, an intelrealsense or opencv camera config)."
            )
        self.arm = make_xarm_api(cfg.ip)
        if not getattr(self.arm, "connected", False):
            self.arm = None
            raise ConnectionError(
                f"Could not connect to the xArm at {cfg.ip}: check the cable, the IP and that "
                "the controller is powered on and not held by another program."
            )
        self._call("clean_warn")
        self._call("clean_error")
        self.configure()
        for camera in self.cameras.values():
            camera.connect()

    @_stops_on_failure
    def configure(self) -> None:
        """Clear the mode, move home (slow, blocking) and set the gripper as the task starts."""
        cfg = self.config
        self._call("motion_enable", enable=True)
        self._call("set_mode", 0)  # position mode for the slow, blocking move home
        self._call("set_state", 0)
        self._call("set_gripper_mode", 0)
        self._call("set_gripper_enable", True)
        self._call("set_gripper_speed", cfg.gripper_speed)
        home_mm = (np.asarray(cfg.home) * 1000.0).tolist()
        self._call(
            "set_position", *home_mm, *cfg.home_rpy, speed=cfg.home_speed, mvacc=cfg.max_acc, wait=True
        )
        # Reach holds the red object: closed and locked. Pick starts open.
        self._set_gripper(closed=cfg.task == "reach", wait=True)
        self._call("set_mode", cfg.motion_mode)
        self._call("set_state", 0)

    def _set_gripper(self, closed: bool, wait: bool = False) -> None:
        cfg = self.config
        pos = cfg.gripper_closed if closed else cfg.gripper_open
        self._call("set_gripper_position", pos, wait=wait, speed=cfg.gripper_speed)
        self._gripper_closed = closed

    # ------------------------------------------------------------------ observations and commands

    def _measured_position(self) -> np.ndarray:
        pose = self._call("get_position")
        return np.asarray(pose[:3], np.float64) / 1000.0

    def _gripper_opening(self) -> float:
        cfg = self.config
        pos = float(self._call("get_gripper_position"))
        return float(np.clip((pos - cfg.gripper_closed) / (cfg.gripper_open - cfg.gripper_closed), 0.0, 1.0))

    @_stops_on_failure
    def get_observation(self) -> dict[str, Any]:
        self._require_connected()
        ee = self._measured_position()
        obs: dict[str, Any] = {
            "ee_x": float(ee[0]),
            "ee_y": float(ee[1]),
            "ee_z": float(ee[2]),
            "gripper_pos": self._gripper_opening(),
        }
        for name, camera in self.cameras.items():
            obs[name] = square_image(camera.async_read(), self.config.image_size)
        return obs

    @_stops_on_failure
    def send_action(self, action: dict[str, Any]) -> dict[str, Any]:
        self._require_connected()
        cfg = self.config
        delta, gripper = action_deltas(action, cfg.task)
        current = self._measured_position()
        target = safe_target(current, delta, cfg.step_size, self.limits)
        command = gripper_command(gripper) if gripper is not None else None  # checked before any motion
        self._call(
            "set_position",
            *(target * 1000.0).tolist(),
            *cfg.home_rpy,
            speed=cfg.max_speed * 1000.0,
            mvacc=cfg.max_acc,
            wait=False,
        )
        if command not in (None, "stay") and (command == "close") != self._gripper_closed:
            self._set_gripper(closed=command == "close")
        sent = dict(zip(DELTA_KEYS, ((target - current) / cfg.step_size).tolist(), strict=True))
        return {**sent, **({"gripper": gripper} if gripper is not None else {})}

    def detect_success(self, observation: dict[str, Any]) -> bool | None:
        """The paper's detector where the arm's own state decides it: pick = end-effector above
        `pick_height` with the gripper closed on something (not fully closed). Reach needs the goal,
        which the arm cannot see: None (the operator marks the trial)."""
        if self.config.task != "pick":
            return None
        lifted = observation["ee_z"] - self.config.table_z > self.config.pick_height
        holding = bool(self._gripper_closed) and observation["gripper_pos"] > self.config.gripper_holding
        return bool(lifted and holding)

    def disconnect(self) -> None:
        for camera in self.cameras.values():
            if camera.is_connected:
                camera.disconnect()
        if self.arm is not None:
            self.stop()
            try:
                self.arm.disconnect()
            finally:
                self.arm = None

    def _require_connected(self) -> None:
        if self.arm is None:
            raise ConnectionError("The xarm robot is not connected; call connect() first.")
        if not self.is_connected:
            self._lost("the SDK reports it disconnected")
