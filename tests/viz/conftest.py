"""A tiny real dataset (2 episodes of 12 frames, 32x32 images) and an .rrd reader for the viz tests."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest
from support import TINY_ENV, image, read_rrd, scalar

from lfs_lerobot.presets import load_preset

PRESET = "dmc_reacher_easy"
EPISODE_LENGTH = TINY_ENV["episode_length"]


def tiny_env_settings(**overrides) -> dict:
    return {**load_preset("dataset", PRESET)["env"], **TINY_ENV, **overrides}


@pytest.fixture(scope="session")
def dataset_root(tiny_reacher_dataset) -> Path:
    return tiny_reacher_dataset


@pytest.fixture(scope="session")
def dataset(dataset_root):
    from lerobot.datasets import LeRobotDataset

    return LeRobotDataset(f"lfs/{PRESET}", root=dataset_root)


@pytest.fixture
def rrd() -> SimpleNamespace:
    """The helpers, as a fixture: conftest modules are not importable from tests."""
    return SimpleNamespace(read=read_rrd, image=image, scalar=scalar, env_settings=tiny_env_settings)
