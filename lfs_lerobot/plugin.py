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
    LFS_FRAME_CACHE=1, LeRobot's dataset reads video frames through lfs_lerobot.frame_cache; with
    LFS_TRAIN_LOSS=<file>, a running lerobot-train records every step's loss there (train_loss.py)."""
    for name in REGISTERING_MODULES:
        importlib.import_module(name)
    if os.environ.get("LFS_FRAME_CACHE") == "1":
        from lfs_lerobot import frame_cache

        frame_cache.enable()
    if os.environ.get("LFS_TRAIN_LOSS"):
        from lfs_lerobot import train_loss

        train_loss.enable(os.environ["LFS_TRAIN_LOSS"])
