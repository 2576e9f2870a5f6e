"""Teleoperators for the xArm path: `spacemouse` (3Dconnexion, pyspacemouse) and `scripted` (the twin's
privileged demonstrator). Exported lazily, as LeRobot looks for `<Name>` next to `<Name>Config`."""

from __future__ import annotations

import importlib

_LAZY = {
    "SpaceMouse": "lfs_lerobot.robot.teleop.spacemouse",
    "ScriptedTeleop": "lfs_lerobot.robot.teleop.scripted",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
