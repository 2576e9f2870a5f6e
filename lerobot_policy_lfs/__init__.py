"""LeRobot plugin entry: LeRobot imports this module (the distribution's name) before parsing argv.

Importing it registers every lfs_lerobot type (policies, envs) with LeRobot's registries.
"""

from lfs_lerobot.plugin import register_all

register_all()
