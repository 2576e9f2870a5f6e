"""Adroit hand tasks (pen, relocate) as gymnasium envs with pixel + proprioception observations.

Built on gymnasium-robotics' `AdroitHandPen-v1` / `AdroitHandRelocate-v1` (the same XML, cameras,
45-d / 39-d state and reset ranges as mj_envs v0), with v0's episode lengths and DAPG's success
rule: an episode succeeds once more than `success_steps` of its steps achieved the goal.
Observations are `{"pixels": {camera: HxWx3 uint8}, "agent_pos": hand joint angles}`.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from lfs_lerobot.envs.render_quality import check_render_quality, fast_model, fast_scene


@dataclass(frozen=True)
class AdroitTask:
    gym_id: str
    hand_dofs: int  # agent_pos = qpos[:hand_dofs] = state[:hand_dofs]
    state_dim: int  # the privileged state vector the DAPG experts read
    success_steps: int  # success = more than this many goal-achieved steps (DAPG evaluate_success)
    episode_length: int  # mj_envs v0 max_episode_steps
    description: str


# Kept as data so that building a config never loads a simulator; tests/envs/test_adroit.py checks it.
ADROIT_TASKS = {
    "pen": AdroitTask("AdroitHandPen-v1", 24, 45, 20, 100,
                      "Adroit pen: rotate the blue pen in hand to match the green target's orientation"),
    "relocate": AdroitTask("AdroitHandRelocate-v1", 30, 39, 25, 200,
                           "Adroit relocate: pick up the blue ball and move it to the green target"),
}
CONTROL_DT = 0.01  # frame_skip 5 x timestep 0.002 s, for both tasks


def adroit_task(name: str) -> AdroitTask:
    if name not in ADROIT_TASKS:
        raise ValueError(f"Unknown Adroit task '{name}'. Valid tasks: {', '.join(ADROIT_TASKS)}.")
    return ADROIT_TASKS[name]


def adroit_fps() -> int:
    return round(1.0 / CONTROL_DT)


class AdroitEnv(gym.Env):
    """One Adroit task; `info["is_success"]` turns True once the goal was held long enough, and stays True.

    Episodes never terminate early (as in gymnasium-robotics v1; v0 pen also ended on a dropped pen,
    which a policy cannot recover from anyway); the step limit comes from the TimeLimit wrapper.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": adroit_fps()}

    def __init__(
        self,
        task: str = "pen",
        cameras: tuple[str, ...] | list[str] = ("fixed", "vil_camera"),
        image_size: int = 256,
        render_mode: str = "rgb_array",
        render_quality: str = "default",
    ):
        import gymnasium_robotics  # noqa: F401  (registers the Adroit ids; deferred: loads MuJoCo)

        spec = adroit_task(task)
        self._task = spec
        self.task_name = task
        self.task_description = spec.description
        self.task = self.task_description
        self.cameras = tuple(cameras)
        self.image_size = int(image_size)
        self.render_mode = render_mode
        self.render_quality = check_render_quality(render_quality)
        # The raw env, without gym.make's 200-step TimeLimit and checkers; it renders nothing itself
        # (its width/height only size the model's offscreen buffer, which our renderer draws into).
        size = max(self.image_size, 1)
        self._env = gym.make(spec.gym_id, disable_env_checker=True, width=size, height=size).unwrapped
        self.action_space = self._env.action_space
        self.state_names = [self._env.model.joint(i).name for i in range(spec.hand_dofs)]
        image_space = gym.spaces.Box(0, 255, (self.image_size, self.image_size, 3), dtype=np.uint8)
        self.observation_space = gym.spaces.Dict({
            "pixels": gym.spaces.Dict(dict.fromkeys(self.cameras, image_space)),
            "agent_pos": gym.spaces.Box(-np.inf, np.inf, (spec.hand_dofs,), dtype=np.float32),
        })
        self._renderer = None  # one mujoco.Renderer for every camera and step, made on first use
        self._goal_steps = 0
        self._last_obs: dict | None = None

    @property
    def model(self):
        return self._env.model

    @property
    def data(self):
        return self._env.data

    def state_vector(self) -> np.ndarray:
        """The 45-d (pen) / 39-d (relocate) true state: for privileged oracles only, never for policies."""
        return self._env._get_obs()

    def render_cameras(self) -> dict[str, np.ndarray]:
        if not self.cameras:
            return {}
        if self._renderer is None:
            import mujoco  # deferred: the simulator, only when rendering

            if self.render_quality == "fast":
                fast_model(self.model)
            self._renderer = mujoco.Renderer(self.model, self.image_size, self.image_size)
            if self.render_quality == "fast":
                fast_scene(self._renderer.scene)
        frames = {}
        for cam in self.cameras:
            self._renderer.update_scene(self.data, camera=cam)
            frames[cam] = self._renderer.render()  # a fresh upright HxWx3 uint8 array
        return frames

    def _observation(self) -> dict:
        agent_pos = self.data.qpos[: self._task.hand_dofs].astype(np.float32)
        self._last_obs = {"pixels": self.render_cameras(), "agent_pos": agent_pos}
        return self._last_obs

    def _info(self, goal_achieved: bool) -> dict:
        return {"is_success": self._goal_steps > self._task.success_steps, "success": goal_achieved,
                "goal_steps": self._goal_steps}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        # Seeds the task's own RNG (target / object placement); options may carry initial_state_dict.
        self._env.reset(seed=seed, options=options)
        self._goal_steps = 0
        return self._observation(), self._info(False)

    def step(self, action):
        state, reward, _, _, info = self._env.step(np.asarray(action, dtype=np.float64))
        if self.task_name == "relocate":
            # gymnasium-robotics 1.4.2 flipped the sign of v0's -0.1 * |palm - object| term; restore v0.
            reward -= 0.2 * float(np.linalg.norm(state[30:33]))
        self._goal_steps += bool(info["success"])
        return self._observation(), float(reward), False, False, self._info(bool(info["success"]))

    def render(self) -> np.ndarray:
        if self._last_obs is None:
            return self.render_cameras()[self.cameras[0]]
        return self._last_obs["pixels"][self.cameras[0]]

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self._env.close()
