"""`scripted`: the twin's privileged demonstrator as a LeRobot Teleoperator (headless recording)."""

from __future__ import annotations

from typing import Any

from lfs_lerobot.robot.sim.expert import ScriptedExpert
from lfs_lerobot.robot.sim.robot import active_twin
from lfs_lerobot.robot.teleop.base import EndEffectorTeleop
from lfs_lerobot.robot.teleop.configuration_teleop import ScriptedTeleopConfig


class ScriptedTeleop(EndEffectorTeleop):
    config_class = ScriptedTeleopConfig
    name = "scripted"

    def __init__(self, config: ScriptedTeleopConfig):
        super().__init__(config)
        self.config = config
        self.expert = None
        self._episode = None

    @property
    def is_connected(self) -> bool:
        return self.expert is not None

    def connect(self, calibrate: bool = True) -> None:
        self.expert = ScriptedExpert(self.config.noise, self.config.gain, self.config.seed)

    def get_action(self) -> dict[str, Any]:
        twin = active_twin()  # connected after the teleop (lerobot-record's order), so looked up here
        if twin.episode_index != self._episode:  # the twin started a new scene
            self._episode = twin.episode_index
            self.expert.reset()
        return self.expert.act(twin)

    def disconnect(self) -> None:
        self.expert = None
