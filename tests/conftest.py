"""Shared fixtures: tiny real datasets collected by the real oracle and simulator."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

from support import reacher_plan  # noqa: E402

from lfs_lerobot.collect import collect  # noqa: E402


@pytest.fixture(scope="session")
def tiny_reacher_dataset(tmp_path_factory) -> Path:
    """2 episodes x 12 frames of 32x32 reacher, collected once per test session."""
    return collect(reacher_plan(tmp_path_factory.mktemp("data") / "reacher"))
