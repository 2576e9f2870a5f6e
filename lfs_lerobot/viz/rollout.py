"""Record every episode an env plays into one Rerun .rrd file (`--env.rerun_path=FILE`)."""

from __future__ import annotations

import atexit
import uuid
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import rerun as rr


def action_names(env: gym.Env) -> list[str]:
    """Actuator names for MuJoCo/dm_control envs, else the action indices."""
    sim = env.unwrapped
    n = int(np.prod(env.action_space.shape))
    if hasattr(sim, "physics"):
        model = sim.physics.model
        names = [model.id2name(i, "actuator") or str(i) for i in range(model.nu)]
        if len(names) == n:
            return names
    return [str(i) for i in range(n)]


def _cameras(obs: Any) -> dict[str, np.ndarray]:
    pixels = obs.get("pixels", {}) if isinstance(obs, dict) else {}
    return dict(pixels) if isinstance(pixels, dict) else {"pixels": pixels}


class _Recording:
    """The stream and per-episode state; kept apart from the wrapper so atexit can close it."""

    def __init__(self, path: Path, fps: float, names: list[str]):
        self.stream = rr.RecordingStream("lfs_lerobot_rollout", recording_id=uuid.uuid4())
        self.stream.save(path)
        self.fps, self.names = fps, [rr.escape_entity_path_part(n) for n in names]
        self.episode = -1
        self.step = 0
        self.ret = 0.0
        self.success = False
        self.open = False  # an episode with at least one step and no summary yet
        self.pending: dict[str, np.ndarray] = {}  # the observation the next action acts on
        self.closed = False

    def reset(self, obs: Any) -> None:
        self.end_episode()
        self.pending = _cameras(obs)

    def record_step(self, action: Any, reward: float, info: dict) -> None:
        if not self.open:  # indices count episodes that were actually played, not bare resets
            self.episode, self.open = self.episode + 1, True
            self.step, self.ret, self.success = 0, 0.0, False
        s, root = self.stream, f"episode_{self.episode}"
        s.set_time("frame", sequence=self.step)
        s.set_time("time", duration=self.step / self.fps)
        # Same layout as the datasets: frame t holds the image the action was chosen from.
        for cam, img in self.pending.items():
            s.log(f"{root}/camera/{rr.escape_entity_path_part(cam)}", rr.Image(np.asarray(img)))
        for name, value in zip(self.names, np.asarray(action, np.float64).reshape(-1), strict=False):
            s.log(f"{root}/action/{name}", rr.Scalars(float(value)))
        self.ret += float(reward)
        self.success = self.success or bool(info.get("is_success", False))
        s.log(f"{root}/reward", rr.Scalars(float(reward)))
        s.log(f"{root}/return", rr.Scalars(self.ret))
        s.log(f"{root}/success", rr.Scalars(float(self.success)))
        self.step += 1

    def end_episode(self) -> None:
        if not self.open:
            return
        self.open = False
        text = f"return: {self.ret:.3f}\nsuccess: {self.success}\nlength: {self.step}"
        self.stream.log(f"episode_{self.episode}/summary", rr.TextDocument(text))
        self.stream.flush()  # each finished episode is on disk even if close() never comes

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.end_episode()
        self.stream.flush()
        self.stream.disconnect()  # writes the footer that RrdReader(...).store() needs
        atexit.unregister(self.close)


class RerunRolloutRecorder(gym.Wrapper):
    """Logs each episode under `episode_{k}/` (k from 0) on a `frame` and a `time` (seconds) timeline.

    Per step: `camera/<cam>` images (the observation the action was chosen from, so an episode of
    T steps has T images, as in our datasets), `action/<name>`, `reward`, `return`, `success`;
    at the episode's end a `summary` text. An episode ends on terminated/truncated, at the next
    reset, or at close() (an outer TimeLimit truncates without this wrapper seeing it).
    """

    def __init__(self, env: gym.Env, path: str) -> None:
        super().__init__(env)
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fps = float(env.metadata.get("render_fps") or 1.0)
        self._rec = _Recording(self.path, fps, action_names(env))
        # Registered after rerun's own atexit hook, so it runs first, while the stream still works.
        atexit.register(self._rec.close)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._rec.reset(obs)
        return obs, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._rec.record_step(action, float(reward), info)
        self._rec.pending = _cameras(obs)
        if terminated or truncated:
            self._rec.end_episode()
        return obs, reward, terminated, truncated, info

    @property
    def episodes_recorded(self) -> int:
        return self._rec.episode + 1

    def close(self) -> None:
        self._rec.close()
        super().close()
