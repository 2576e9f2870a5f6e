"""LeRobot EnvConfig `lfs_xarm_sim`: the twin as a gym env for `lerobot-eval` and `lerobot train`'s
evaluation (`--env.type=lfs_xarm_sim --env.task=reach`). Importing it registers the gym id; the
twin's settings (safety limits, scene ranges, fps) come from the robot preset named by `robot`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import gymnasium as gym
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.utils.constants import OBS_STATE

from lfs_lerobot.envs.configuration_envs import LfsEnvConfig
from lfs_lerobot.robot.features import STATE_KEYS, action_keys
from lfs_lerobot.robot.robot_preset import robot_fields
from lfs_lerobot.robot.sim.env import XarmSimEnv

XARM_SIM_GYM_ID = "lfs_lerobot/xarm_sim-v0"

if XARM_SIM_GYM_ID not in gym.registry:
    gym.register(XARM_SIM_GYM_ID, entry_point="lfs_lerobot.robot.sim.configuration_env:make_xarm_sim_env")


def make_xarm_sim_env(rerun_path: str | None = None, **kwargs) -> gym.Env:
    env = XarmSimEnv(**kwargs)
    if rerun_path:
        from lfs_lerobot.viz.rollout import RerunRolloutRecorder  # deferred: Rerun, only when recording

        env = RerunRolloutRecorder(env, rerun_path)
    return env


@EnvConfig.register_subclass("lfs_xarm_sim")
@dataclass
class LfsXarmSimEnvConfig(LfsEnvConfig):
    GYM_ID: ClassVar[str] = XARM_SIM_GYM_ID
    task: str | None = "reach"
    cameras: list[str] = field(default_factory=lambda: ["front"])
    episode_length: int = 50
    robot: str = "xarm7_sim"  # the robot preset holding the twin's settings

    def __post_init__(self):
        fields_ = robot_fields(self.robot, self.task)
        if fields_["type"] != "xarm_sim":
            raise ValueError(
                f"env robot={self.robot} is a {fields_['type']} preset; lfs_xarm_sim needs an "
                "xarm_sim (twin) preset such as xarm7_sim."
            )
        if self.render_quality != "default":  # the twin renders through its robot preset's scene
            raise ValueError(f"render_quality={self.render_quality!r}: the xArm twin renders at 'default'.")
        camera = fields_.get("camera_name", "front")
        if list(self.cameras) not in ([camera], []):  # []: the true state only (the scripted oracle's)
            raise ValueError(f"The twin renders one camera, '{camera}'; got cameras={list(self.cameras)}.")
        self.fps = int(fields_.get("fps", 10))
        self._set_features(len(action_keys(self.task)))
        self.features["agent_pos"] = PolicyFeature(type=FeatureType.STATE, shape=(len(STATE_KEYS),))
        self.features_map["agent_pos"] = OBS_STATE

    @property
    def package_name(self) -> str:
        return __name__

    @property
    def gym_kwargs(self) -> dict:
        kwargs = {**super().gym_kwargs, "episode_length": self.episode_length, "robot": self.robot}
        del kwargs["render_quality"]
        return kwargs

    def recorded_settings(self) -> dict:
        return {**super().recorded_settings(), "robot": self.robot}
