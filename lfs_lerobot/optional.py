"""Optional packages, checked before anything starts: the camera, teleoperator and robot SDKs that only
the real xArm cell needs, and submitit for studies run as jobs. A missing one is one message with its
install command."""

from __future__ import annotations

import importlib.util
from typing import Any

from lfs_lerobot.presets import MissingPackageError

# module -> (what needs it, how to install it)
PACKAGES = {
    "pyrealsense2": ("the Intel RealSense camera (an intelrealsense camera in the robot preset)",
                     "pip install 'lerobot_policy_lfs[realsense]' (or pip install pyrealsense2)"),
    "pyspacemouse": ("teleop=spacemouse",
                     "pip install 'lerobot_policy_lfs[spacemouse]' (or pip install pyspacemouse; it "
                     "also needs the hidapi system library: sudo apt-get install libhidapi-dev)"),
    "xarm": ("the real xArm (a robot preset of type xarm)", "pip install xarm-python-sdk"),
    "submitit": ("lerobot study launcher=slurm / launcher=local_jobs",
                 "pip install 'lerobot_policy_lfs[cluster]' (or pip install submitit)"),
}


def require(module: str) -> None:
    if importlib.util.find_spec(module) is None:
        needs, install = PACKAGES[module]
        raise MissingPackageError(f"{needs} needs the Python package {module}, which is not installed: "
                                  f"{install}.")


def robot_packages(fields: dict[str, Any]) -> list[str]:
    """The optional modules a robot preset's fields need (`type`, `cameras`)."""
    needed = []
    if fields.get("type") == "xarm":
        needed.append("xarm")
    for camera in (fields.get("cameras") or {}).values():
        if isinstance(camera, dict) and camera.get("type") == "intelrealsense":
            needed.append("pyrealsense2")
    return needed


def teleop_packages(teleop: str) -> list[str]:
    return ["pyspacemouse"] if teleop == "spacemouse" else []


def require_all(modules: list[str]) -> None:
    for module in modules:
        require(module)
