"""Robot presets (`robot_cfg/<name>.yaml`) -> `--robot.<field>` flags for lerobot-record, or a RobotConfig."""

from __future__ import annotations

import json
from typing import Any

import draccus
from lerobot.robots.config import RobotConfig

import lfs_lerobot.robot.configuration_xarm  # noqa: F401  (registers xarm / xarm_sim)
from lfs_lerobot.cli.args import flag_value
from lfs_lerobot.presets import PresetError, load_preset, preset_names
from lfs_lerobot.robot.features import TASKS

ROBOT_TYPES = ("xarm", "xarm_sim")


def robot_fields(name: str, task: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The preset's RobotConfig fields, `type` first, for `task` (reach or pick)."""
    preset = load_preset("robot", name)
    if preset.get("type") not in ROBOT_TYPES or not isinstance(preset.get("robot"), dict):
        raise PresetError(
            f"Robot preset '{name}' needs `type:` ({' or '.join(ROBOT_TYPES)}) and a `robot:` "
            "mapping of RobotConfig fields."
        )
    if task not in TASKS:
        raise PresetError(f"task={task}: valid tasks are {', '.join(TASKS)}.")
    return {"type": preset["type"], **preset["robot"], "task": task, **(overrides or {})}


def robot_flags(fields: dict[str, Any]) -> list[str]:
    def value(v: Any) -> str:
        return json.dumps(v) if isinstance(v, dict) else flag_value(v)  # draccus reads JSON as YAML

    return [f"--robot.{key}={value(v)}" for key, v in fields.items()]


def make_robot_config(fields: dict[str, Any]):
    """The RobotConfig the same fields give on lerobot-record's command line."""
    try:
        return draccus.decode(RobotConfig, fields)
    except Exception as error:
        cause = error
        while cause.__cause__ or cause.__context__:  # draccus wraps the config's own message
            cause = cause.__cause__ or cause.__context__
        kind = fields.get("type")
        raise PresetError(f"Robot settings for a {kind} robot are not valid: {cause}") from error


def robot_preset_names() -> list[str]:
    return preset_names("robot")
