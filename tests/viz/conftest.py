"""A tiny real dataset (2 episodes of 12 frames, 32x32 images) and an .rrd reader for the viz tests."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from lfs_lerobot.collect import CollectionPlan, collect
from lfs_lerobot.presets import load_preset

PRESET = "dmc_reacher_easy"
EPISODE_LENGTH = 12


def tiny_env_settings(**overrides) -> dict:
    return {**load_preset("dataset", PRESET)["env"], "image_size": 32, "episode_length": EPISODE_LENGTH,
            **overrides}


@pytest.fixture(scope="session")
def dataset_root(tmp_path_factory) -> Path:
    # Session-scoped: collecting costs seconds and every viz test module reads the same data.
    oracle = load_preset("dataset", PRESET)["oracle"]
    plan = CollectionPlan(preset=PRESET, env=tiny_env_settings(), oracle=oracle, episodes=2,
                          root=tmp_path_factory.mktemp("viz") / "ds", workers=1)
    return collect(plan)


@pytest.fixture(scope="session")
def dataset(dataset_root):
    from lerobot.datasets import LeRobotDataset

    return LeRobotDataset(f"lfs/{PRESET}", root=dataset_root)


def read_rrd(path: Path, timeline: str | None = None) -> dict[str, list[dict]]:
    """Entity path -> its rows (column name -> value), read back with Rerun's own reader."""
    from rerun.experimental import RrdReader

    rows: dict[str, list[dict]] = defaultdict(list)
    for chunk in RrdReader(path).store().stream():
        rows[chunk.entity_path].extend(chunk.to_record_batch().to_pylist())
    if timeline is not None:  # chunks of one entity may come in any order
        for entity_rows in rows.values():
            entity_rows.sort(key=lambda r: r.get(timeline) or 0)
    return dict(rows)


def image(row: dict) -> np.ndarray:
    fmt = row["Image:format"][0]
    return np.asarray(row["Image:buffer"][0], np.uint8).reshape(fmt["height"], fmt["width"], -1)


def scalar(row: dict) -> float:
    return row["Scalars:scalars"][0]


@pytest.fixture
def rrd() -> SimpleNamespace:
    """The helpers, as a fixture: conftest modules are not importable from tests."""
    return SimpleNamespace(read=read_rrd, image=image, scalar=scalar, env_settings=tiny_env_settings)
