"""`xarm_sim`: the twin as a LeRobot Robot, with the real arm's features and safety layer.

Under `lerobot-record` nothing tells a robot where an episode ends (its loop is timed), so the twin
starts the next scene by itself on the first observation after `episode_length` commands, or, when
recording ran slower than real time, `(episode_length + 0.5) / fps` seconds after the episode's first
observation: where `lerobot-record`'s episode loop ends. Evaluation calls `reset_episode` instead,
which turns that off.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from lfs_lerobot.robot.base import XarmRobotBase
from lfs_lerobot.robot.configuration_xarm import XarmSimConfig
from lfs_lerobot.robot.features import action_deltas, gripper_command
from lfs_lerobot.robot.safety import safe_target

# The connected twins of this process, so the scripted teleoperator can read the privileged state.
_ACTIVE: list[XarmSim] = []


def active_twin() -> XarmSim:
    if not _ACTIVE:
        raise RuntimeError(
            "The scripted teleoperator drives the xarm_sim twin only, and no twin is connected "
            "in this process. Use --robot.type=xarm_sim (lerobot record robot=xarm7_sim)."
        )
    return _ACTIVE[-1]


class XarmSim(XarmRobotBase):
    config_class = XarmSimConfig
    name = "xarm_sim"

    def __init__(self, config: XarmSimConfig):
        super().__init__(config)
        self.config = config
        self.cameras: dict = {}  # the image is rendered, not read from a camera device
        self.limits = config.safety_limits()
        self.world = None
        self.episode_index = -1
        self.episode_seed: int | None = None
        self.steps = 0
        self._episode_start: float | None = None  # the episode's first observation (lerobot-record's t=0)
        self._auto_episodes = True

    @property
    def is_connected(self) -> bool:
        return self.world is not None

    def configure(self) -> None:
        pass

    def connect(self, calibrate: bool = True) -> None:
        from lfs_lerobot.robot.sim.world import XarmWorld  # deferred: MuJoCo, only when the twin connects

        self.world = XarmWorld(self.config.task, self.config.image_size, "front", 1.0 / self.config.fps)
        _ACTIVE.append(self)
        self._new_episode(self.config.seed)

    def reset_episode(self, seed: int | None = None) -> None:
        """Start a new scene now (evaluation); from then on episodes change only through this call."""
        self._auto_episodes = False
        self._new_episode(self.config.seed + self.episode_index + 1 if seed is None else seed)

    def _new_episode(self, seed: int) -> None:
        cfg = self.config
        self.episode_index += 1
        self.episode_seed = seed
        self.world.reset(
            np.array(cfg.home),
            np.random.default_rng(seed),
            (cfg.reach_goal_min, cfg.reach_goal_max),
            (cfg.pick_object_min, cfg.pick_object_max),
        )
        self.steps = 0
        self._episode_start = None

    def _episode_over(self) -> bool:
        if self._episode_start is None:
            return False
        # lerobot-record ends an episode once episode_length / fps seconds have passed; the next
        # observation then comes after saving the episode. Half a period of margin keeps an in-episode
        # observation that follows the loop's last time check by microseconds from starting a scene.
        elapsed = time.perf_counter() - self._episode_start
        return self.steps >= self.config.episode_length or (
            self.steps > 0 and elapsed >= (self.config.episode_length + 0.5) / self.config.fps
        )

    def get_observation(self) -> dict[str, Any]:
        self._require_connected()
        if self._auto_episodes and self._episode_over():
            self._new_episode(self.config.seed + self.episode_index + 1)
        if self._episode_start is None:
            self._episode_start = time.perf_counter()
        ee = self.world.ee_pos()
        return {
            "ee_x": float(ee[0]),
            "ee_y": float(ee[1]),
            "ee_z": float(ee[2]),
            "gripper_pos": self.world.gripper_opening(),
            self.config.camera_name: self.world.render(),
        }

    def send_action(self, action: dict[str, Any]) -> dict[str, Any]:
        self._require_connected()
        delta, gripper = action_deltas(action, self.config.task)
        current = self.world.ee_pos()
        target = safe_target(current, delta, self.config.step_size, self.limits)
        command = gripper_command(gripper) if gripper is not None else None
        self.world.step(target, command)
        self.steps += 1
        sent = dict(
            zip(
                ("delta_x", "delta_y", "delta_z"),
                ((target - current) / self.config.step_size).tolist(),
                strict=True,
            )
        )
        return {**sent, **({"gripper": gripper} if gripper is not None else {})}

    # ------------------------------------------------------------------ the paper's success detectors

    def success(self) -> bool:
        """Reach: end-effector within `reach_threshold` of the goal; pick: object above `pick_height`."""
        self._require_connected()
        if self.config.task == "reach":
            return bool(np.linalg.norm(self.world.ee_pos() - self.world.goal) < self.config.reach_threshold)
        return bool(self.world.object_height() > self.config.pick_height)

    def disconnect(self) -> None:
        if self.world is not None:
            self.world.close()
            self.world = None
        if self in _ACTIVE:
            _ACTIVE.remove(self)

    def _require_connected(self) -> None:
        if self.world is None:
            raise RuntimeError("xarm_sim is not connected; call connect() first.")
