"""Registration of our types with LeRobot's registries (import = registration)."""

import importlib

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
    """Import every registering module; cheap (no simulator or torch model is built)."""
    for name in REGISTERING_MODULES:
        importlib.import_module(name)
