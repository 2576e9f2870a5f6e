"""The twin as a gymnasium env in LeRobot's format: a thin layer over the `xarm_sim` Robot, so the
gym env, `lerobot-record` and the on-robot evaluation share its features, safety layer and detectors.

Observations: `{"pixels": {camera: HxWx3 uint8}, "agent_pos": [ee_x, ee_y, ee_z, gripper_pos]}`
(with `cameras=[]`, `agent_pos` only and nothing rendered: for the scripted oracle on the true state);
actions: the task's action keys in order. `info["is_success"]` is the paper's detector, applied at
the last step of the episode (success is judged at the end of a trial).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from lfs_lerobot.robot.features import STATE_KEYS, TASK_DESCRIPTIONS, action_keys
from lfs_lerobot.robot.robot_preset import make_robot_config, robot_fields
from lfs_lerobot.robot.sim.robot import XarmSim


class XarmSimEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        task: str = "reach",
        cameras: tuple[str, ...] | list[str] = ("front",),
        image_size: int = 256,
        episode_length: int = 50,
        robot: str = "xarm7_sim",
        render_mode: str = "rgb_array",
    ):
        config = make_robot_config(
            robot_fields(robot, task, {"image_size": int(image_size), "episode_length": int(episode_length)})
        )
        self.twin = XarmSim(config)
        self.twin.connect()
        self.camera = config.camera_name
        self.renders = bool(list(cameras))
        self.keys = action_keys(task)
        self.episode_length = int(episode_length)
        self.task_description = TASK_DESCRIPTIONS[task]
        self.task = self.task_description
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": config.fps}
        self.action_space = gym.spaces.Box(-1.0, 1.0, (len(self.keys),), dtype=np.float32)
        if task == "pick":  # gripper in keyboard_ee's 0 / 1 / 2
            self.action_space = gym.spaces.Box(
                np.array([-1, -1, -1, 0], np.float32), np.array([1, 1, 1, 2], np.float32), dtype=np.float32
            )
        image = gym.spaces.Box(0, 255, (config.image_size, config.image_size, 3), dtype=np.uint8)
        spaces = {"agent_pos": gym.spaces.Box(-np.inf, np.inf, (len(STATE_KEYS),), dtype=np.float32)}
        if self.renders:
            spaces["pixels"] = gym.spaces.Dict({self.camera: image})
        self.observation_space = gym.spaces.Dict(spaces)
        self.state_names = list(STATE_KEYS)
        self._steps = 0
        self._last: dict | None = None

    def _observation(self) -> dict:
        if not self.renders:
            world = self.twin.world
            self._last = {"agent_pos": np.array([*world.ee_pos(), world.gripper_opening()], np.float32)}
            return self._last
        obs = self.twin.get_observation()
        self._last = {
            "pixels": {self.camera: obs[self.camera]},
            "agent_pos": np.array([obs[k] for k in STATE_KEYS], np.float32),
        }
        return self._last

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.twin.reset_episode(seed)
        self._steps = 0
        return self._observation(), {"is_success": False}

    def step(self, action):
        action = np.asarray(action, np.float64).reshape(-1)
        self.twin.send_action(dict(zip(self.keys, action.tolist(), strict=True)))
        self._steps += 1
        success = self._steps >= self.episode_length and self.twin.success()
        return self._observation(), float(success), False, False, {"is_success": bool(success)}

    def render(self) -> np.ndarray:
        return (self._last or self._observation())["pixels"][self.camera]

    def close(self) -> None:
        self.twin.disconnect()
