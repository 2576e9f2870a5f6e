"""Shared fixtures: tiny real datasets collected by the real oracle and simulator."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

from lfs_lerobot.collect import CollectionPlan, collect  # noqa: E402
from lfs_lerobot.presets import load_preset  # noqa: E402

TINY_ENV = {"image_size": 32, "episode_length": 12}


def reacher_plan(root: Path, episodes: int = 2, workers: int = 1, **env) -> CollectionPlan:
    preset = load_preset("dataset", "dmc_reacher_easy")
    return CollectionPlan(preset="dmc_reacher_easy", env={**preset["env"], **TINY_ENV, **env},
                          oracle=preset["oracle"], episodes=episodes, root=root, workers=workers)


@pytest.fixture(scope="session")
def tiny_reacher_dataset(tmp_path_factory) -> Path:
    """2 episodes x 12 frames of 32x32 reacher, collected once per test session."""
    return collect(reacher_plan(tmp_path_factory.mktemp("data") / "reacher"))
