"""Registration of our types with LeRobot's registries (import = registration)."""

import importlib
import os

# Modules whose import registers a LeRobot config subclass (and the gym ids they need).
REGISTERING_MODULES = (
    "lfs_lerobot.policies.lfs.configuration_lfs",
    "lfs_lerobot.policies.pretrained.configuration_pretrained",
    "lfs_lerobot.envs.configuration_envs",
    "lfs_lerobot.robot.configuration_xarm",
    "lfs_lerobot.robot.teleop.configuration_teleop",
    "lfs_lerobot.robot.sim.configuration_env",
)


def register_all() -> None:
    """Import every registering module; cheap (no simulator or torch model is built). With
    LFS_FRAME_CACHE=1, LeRobot's dataset reads video frames through lfs_lerobot.frame_cache."""
    for name in REGISTERING_MODULES:
        importlib.import_module(name)
    if os.environ.get("LFS_FRAME_CACHE") == "1":
        from lfs_lerobot import frame_cache

        frame_cache.enable()
