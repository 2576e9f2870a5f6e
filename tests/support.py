"""Helpers shared by the tests (plain functions; fixtures live in conftest.py)."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from lfs_lerobot.collect import CollectionPlan
from lfs_lerobot.presets import load_preset

TINY_ENV = {"image_size": 32, "episode_length": 12}


def reacher_plan(root: Path | None, episodes: int = 2, workers: int = 1, **env) -> CollectionPlan:
    preset = load_preset("dataset", "dmc_reacher_easy")
    return CollectionPlan(preset="dmc_reacher_easy", env={**preset["env"], **TINY_ENV, **env},
                          oracle=preset["oracle"], episodes=episodes, root=root, workers=workers)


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


# The hand_dapg expert files, where a machine keeps a copy (the tests that need them skip otherwise).
DAPG_FILES = Path("/work/shared/oracles/dapg")


needs_dapg_files = pytest.mark.skipif(not DAPG_FILES.is_dir(), reason="shared DAPG policy files not present")


def dapg_file(task: str) -> Path:
    return DAPG_FILES / f"{task}-v0.pickle"
