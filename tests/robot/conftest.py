"""A tiny twin dataset recorded once per session by the real `lerobot record` -> `lerobot-record` path."""

from __future__ import annotations

from pathlib import Path

import pytest

from lfs_lerobot.cli import main

TINY = {"image_size": 32, "episode_length": 8}


def record_args(root: Path, task: str = "pick", episodes: int = 2) -> list[str]:
    return ["record", "robot=xarm7_sim", f"task={task}", "teleop=scripted", f"episodes={episodes}",
            f"root={root}", *(f"{k}={v}" for k, v in TINY.items())]


@pytest.fixture(scope="session")
def twin_dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("xarm") / "xarm_pick"
    assert main(record_args(root)) == 0
    return root
