"""DMControl suite tasks as gymnasium envs with pixel observations, in LeRobot's env format.

Observations are `{"pixels": {camera: HxWx3 uint8}}` (LeRobot turns them into
`observation.images.<camera>`). The same `render_cameras` serves dataset collection and
evaluation, so the frames a policy sees at evaluation are the frames it was trained on, unless an
evaluation asks for a test domain (`distraction`: lfs_lerobot/envs/distraction.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from lfs_lerobot.envs.distraction import Distraction, check_distraction
from lfs_lerobot.envs.render_quality import check_render_quality, fast_model


@dataclass(frozen=True)
class DmcTask:
    domain: str
    task: str
    control_timestep: float  # seconds per simulator-control step (dm_control's control_timestep)
    action_dim: int


# Checked against dm_control by tests/envs/test_dmc.py; kept as data so that building a config
# (which happens on every CLI call) never has to load a simulator.
DMC_TASKS = {
    "reacher_easy": DmcTask("reacher", "easy", 0.02, 2),
    "finger_spin": DmcTask("finger", "spin", 0.02, 2),
    "cheetah_run": DmcTask("cheetah", "run", 0.01, 6),
    "walker_stand": DmcTask("walker", "stand", 0.025, 6),
    "walker_walk": DmcTask("walker", "walk", 0.025, 6),
}


def dmc_task(name: str) -> DmcTask:
    if name not in DMC_TASKS:
        raise ValueError(f"Unknown DMControl task '{name}'. Valid tasks: {', '.join(DMC_TASKS)}.")
    return DMC_TASKS[name]


def dmc_fps(name: str, action_repeat: int) -> int:
    return round(1.0 / (dmc_task(name).control_timestep * action_repeat))


class DmcEnv(gym.Env):
    """One dm_control suite task; each policy step repeats the action `action_repeat` times.

    Rewards are summed over the repeat, so returns stay on DMC's 0-1000 scale. DMControl has no
    success signal: `info["is_success"]` is always False (report returns for these tasks).

    `distraction` ("none", "color_hard" or "video", with `background_dir` for video) renders the
    task in a test domain, drawn per episode from the episode's seed (lfs_lerobot/envs/distraction.py).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        task: str = "reacher_easy",
        cameras: tuple[str, ...] | list[str] = ("fixed",),
        image_size: int = 256,
        action_repeat: int = 2,
        render_mode: str = "rgb_array",
        render_quality: str = "default",
        distraction: str = "none",
        background_dir: str | None = None,
    ):
        from dm_control import suite  # deferred: the simulator, only when an env is built (not its config)

        spec = dmc_task(task)
        self.task_name = task
        self.task_description = f"dm_control {spec.domain} {spec.task}"
        self.task = self.task_description
        self.cameras = tuple(cameras)
        self.image_size = int(image_size)
        self.action_repeat = int(action_repeat)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": dmc_fps(task, action_repeat)}
        self._env = suite.load(spec.domain, spec.task, task_kwargs={"random": 0})
        self.render_quality = check_render_quality(render_quality)
        self._render_flags = None
        if self.render_quality == "fast":
            # Read when dm_control makes its rendering context (the first render), so set before it.
            fast_model(self._env.physics.model.ptr)
            self._render_flags = {"shadow": False, "reflection": False}
        self.distraction = check_distraction(distraction, background_dir)
        self._test_domain = None if distraction == "none" else Distraction(distraction, self.image_size,
                                                                          background_dir)
        self._step = 0  # policy steps into the episode (the video background's clock)
        action_spec = self._env.action_spec()
        self.action_space = gym.spaces.Box(
            action_spec.minimum.astype(np.float32), action_spec.maximum.astype(np.float32), dtype=np.float32
        )
        image_space = gym.spaces.Box(0, 255, (self.image_size, self.image_size, 3), dtype=np.uint8)
        self.observation_space = gym.spaces.Dict(
            {"pixels": gym.spaces.Dict(dict.fromkeys(self.cameras, image_space))}
        )
        self._last_obs: dict | None = None

    @property
    def physics(self):
        """The live simulator state: for privileged oracles only, never for policies."""
        return self._env.physics

    @property
    def physics_steps_per_control(self) -> int:
        return self._env._n_sub_steps

    @property
    def physics_steps_per_action(self) -> int:
        """MuJoCo steps that one `step()` advances: action repeat x dm_control's substeps."""
        return self.action_repeat * self._env._n_sub_steps

    def state_vector(self) -> np.ndarray:
        """dm_control's own state observation, flattened: for oracles and analysis, never for policies."""
        observation = self._env.task.get_observation(self.physics)
        return np.concatenate([np.ravel(v) for v in observation.values()]).astype(np.float32)

    def render_cameras(self) -> dict[str, np.ndarray]:
        # dm_control returns a flipped view; hand out plain arrays.
        size = self.image_size
        render = self.physics.render
        flags = self._render_flags
        frames = {cam: np.ascontiguousarray(render(size, size, camera_id=cam, render_flag_overrides=flags))
                  for cam in self.cameras}
        if self._test_domain is not None:
            frames = {cam: self._test_domain.draw(self.physics, cam, frame, self._step)
                      for cam, frame in frames.items()}
        return frames

    def _observation(self) -> dict:
        self._last_obs = {"pixels": self.render_cameras()}
        return self._last_obs

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            # dm_control draws the episode's initial state from the task's RandomState.
            self._env.task.random.seed(seed)
        self._env.reset()
        self._step = 0
        if self._test_domain is not None:  # unseeded resets draw their domain from the env's own generator
            episode_seed = seed if seed is not None else int(self.np_random.integers(2**31))
            self._test_domain.start_episode(self.physics, episode_seed)
        return self._observation(), {"is_success": False}

    def step(self, action):
        action = np.asarray(action, dtype=np.float64)
        reward, time_step = 0.0, None
        for _ in range(self.action_repeat):
            time_step = self._env.step(action)
            reward += float(time_step.reward or 0.0)
            if time_step.last():
                break
        self._step += 1
        # dm_control's own limit (1000 control steps) ends the episode as a truncation.
        truncated = bool(time_step.last())
        return self._observation(), reward, False, truncated, {"is_success": False}

    def render(self) -> np.ndarray:
        if self._last_obs is None:
            return self.render_cameras()[self.cameras[0]]
        return self._last_obs["pixels"][self.cameras[0]]

    def close(self) -> None:
        self._env.close()
        # its rendering contexts, now: left to the interpreter's exit, they are freed after EGL's display
        self._env.physics.free()
