"""Simulator tasks as gymnasium envs, and the LeRobot EnvConfigs that build them."""

import os

# Headless machines render MuJoCo through EGL; this must be set before dm_control is imported.
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")
