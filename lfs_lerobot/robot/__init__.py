"""The xArm 7 path: the real arm (`xarm`), its MuJoCo twin (`xarm_sim`), teleoperators, evaluation.

LeRobot finds a robot class next to its config (`XarmConfig` -> `Xarm` in this package), so the
device classes are exported here, lazily: importing the configs (what plugin registration does on
every LeRobot command) must not load MuJoCo or the xArm SDK.
"""

from __future__ import annotations

import importlib

_LAZY = {"Xarm": "lfs_lerobot.robot.xarm", "XarmSim": "lfs_lerobot.robot.sim.robot"}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
