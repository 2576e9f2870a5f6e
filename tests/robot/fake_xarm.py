"""A fake of xarm-python-sdk's XArmAPI at the SDK boundary, and a camera frame source, shared by the
real-arm tests (imported by name, as twin_recording.py)."""

from __future__ import annotations

import numpy as np

STOP = "emergency_stop"


class FakeXArmAPI:
    """Records calls; `codes` makes a call return an error code, `errors` sets error_code after a call,
    `raises` makes a call raise."""

    def __init__(self, ip: str):
        self.ip, self.connected = ip, True
        self.calls: list[tuple[str, tuple, dict]] = []
        self.error_code, self.warn_code, self.state = 0, 0, 0
        self.codes: dict[str, int] = {}
        self.errors: dict[str, int] = {}
        self.raises: dict[str, BaseException] = {}
        self.pose = [400.0, 0.0, 250.0, 180.0, 0.0, 0.0]
        self.gripper = 850.0

    def _record(self, name, args, kwargs, value=None):
        self.calls.append((name, args, kwargs))
        if name in self.raises:
            raise self.raises.pop(name)
        if name in self.errors:
            self.error_code = self.errors.pop(name)
        code = self.codes.pop(name, 0)
        return code if value is None else (code, value)

    def __getattr__(self, name):  # every SDK method the driver uses
        if name.startswith("_") or name in ("get_position", "get_gripper_position"):
            raise AttributeError(name)

        def method(*args, **kwargs):
            if name == "set_position" and len(args) >= 3:
                self.pose[:3] = args[:3]
            if name == "set_gripper_position":
                self.gripper = args[0]
            if name == "clean_error":
                self.error_code = 0
            if name == "clean_warn":
                self.warn_code = 0
            if name in ("set_state", STOP):
                self.state = args[0] if args else 4
            if name == "disconnect":
                self.connected = False
            return self._record(name, args, kwargs)

        return method

    def get_position(self, *args, **kwargs):
        return self._record("get_position", args, kwargs, list(self.pose))

    def get_gripper_position(self, *args, **kwargs):
        return self._record("get_gripper_position", args, kwargs, self.gripper)

    def names(self) -> list[str]:
        return [c[0] for c in self.calls]


class FrameSource:
    is_connected = False

    def connect(self, warmup: bool = True):
        self.is_connected = True

    def async_read(self, timeout_ms: float = 200):
        return np.full((480, 640, 3), 127, np.uint8)

    def disconnect(self):
        self.is_connected = False
