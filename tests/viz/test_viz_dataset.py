"""Dataset episodes and augmentation previews written to .rrd and read back with Rerun's reader."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from rerun.experimental import RrdReader

from lfs_lerobot.policies.augment import random_shift
from lfs_lerobot.viz.dataset import (
    log_augmentation_preview,
    log_dataset_episode,
    rrd_file,
    save_dataset_episode,
)

EPISODE = 1  # the second episode: its rows do not start at 0


def _episode_rows(dataset, episode: int) -> dict:
    ep = dataset.meta.episodes[episode]
    return dataset.hf_dataset[ep["dataset_from_index"] : ep["dataset_to_index"]]


def test_dataset_episode_round_trip(dataset, rrd, tmp_path):
    path = save_dataset_episode(dataset, EPISODE, tmp_path / "out" / "episode.rrd")
    entities = set(RrdReader(path).store().schema().entity_paths())
    assert entities == {"/camera/fixed", "/action/shoulder", "/action/wrist", "/next.reward", "/next.done",
                        "/next.success", "/task", "/summary"}
    rows = rrd.read(path, timeline="frame_index")
    truth = _episode_rows(dataset, EPISODE)
    n = len(truth["index"])
    assert n == 12 and len(rows["/camera/fixed"]) == n
    assert [r["frame_index"] for r in rows["/camera/fixed"]] == list(range(n))
    assert rrd.image(rows["/camera/fixed"][0]).shape == (32, 32, 3)
    actions = torch.stack(truth["action"]).numpy()
    for i, name in enumerate(["shoulder", "wrist"]):
        np.testing.assert_allclose([rrd.scalar(r) for r in rows[f"/action/{name}"]], actions[:, i], rtol=1e-6)
    rewards = torch.stack(truth["next.reward"]).reshape(-1).numpy()
    np.testing.assert_allclose([rrd.scalar(r) for r in rows["/next.reward"]], rewards, rtol=1e-6)
    assert [rrd.scalar(r) for r in rows["/next.done"]] == [0.0] * (n - 1) + [1.0]
    assert rows["/task"][0]["TextDocument:text"] == ["dm_control reacher easy"]
    summary = rows["/summary"][0]["TextDocument:text"][0]
    assert f"return: {rewards.sum()}" in summary and "seed: 1" in summary and f"frames: {n}" in summary


def test_dataset_loaded_with_one_episode(dataset_root, dataset, rrd, tmp_path):
    from lerobot.datasets import LeRobotDataset

    # Row positions differ from absolute indices when a dataset is loaded with `episodes=`.
    only = LeRobotDataset("lfs/dmc_reacher_easy", root=dataset_root, episodes=[EPISODE])
    with rrd_file(tmp_path / "one.rrd", "one") as stream:
        summary = log_dataset_episode(only, EPISODE, stream)
    rewards = torch.stack(_episode_rows(dataset, EPISODE)["next.reward"])
    assert summary["frames"] == 12 and summary["cameras"] == ["fixed"] and summary["seed"] == 1
    assert summary["return"] == pytest.approx(float(rewards.sum())) and summary["success"] is False
    rows = rrd.read(tmp_path / "one.rrd", timeline="frame_index")
    expected = torch.stack(_episode_rows(dataset, EPISODE)["action"])[:, 0].numpy()
    np.testing.assert_allclose([rrd.scalar(r) for r in rows["/action/shoulder"]], expected, rtol=1e-6)


def _matches_shift(raw: np.ndarray, out: np.ndarray, pad: int) -> bool:
    h, w = raw.shape[:2]
    padded = np.pad(raw, ((pad, pad), (pad, pad), (0, 0)), mode="edge")  # random_shift pads by replication
    return any(np.array_equal(padded[dy : dy + h, dx : dx + w], out)
               for dy in range(2 * pad + 1) for dx in range(2 * pad + 1))


def test_augmentation_preview_random_shift(dataset, rrd, tmp_path):
    torch.manual_seed(0)
    path = tmp_path / "preview.rrd"
    with rrd_file(path, "preview") as stream:
        summary = log_augmentation_preview(dataset, EPISODE, lambda s: random_shift(s, pad=2), stream)
    assert summary == {"episode": EPISODE, "frames": 12, "cameras": ["fixed"]}
    rows = rrd.read(path, timeline="frame_index")
    assert {"/raw/fixed", "/augmented/fixed"} <= rows.keys()
    raw = [rrd.image(r) for r in rows["/raw/fixed"]]
    out = [rrd.image(r) for r in rows["/augmented/fixed"]]
    assert len(raw) == len(out) == 12
    assert all(_matches_shift(r, o, pad=2) for r, o in zip(raw, out, strict=True))
    assert any(not np.array_equal(r, o) for r, o in zip(raw, out, strict=True))


def test_augmentation_preview_stacks_clamped_history(dataset, rrd, tmp_path):
    # An "augmentation" that averages the stack exposes which frames were stacked.
    path = tmp_path / "mean.rrd"
    with rrd_file(path, "preview") as stream:
        log_augmentation_preview(dataset, EPISODE, lambda s: s.mean(1, keepdim=True).expand_as(s), stream)
    rows = rrd.read(path, timeline="frame_index")
    raw = np.stack([rrd.image(r) for r in rows["/raw/fixed"]]).astype(float)
    out = np.stack([rrd.image(r) for r in rows["/augmented/fixed"]]).astype(float)
    for t in range(len(raw)):
        expected = raw[[max(t - 2, 0), max(t - 1, 0), t]].mean(0)
        assert np.abs(out[t] - expected).max() <= 1.0  # rounding to uint8 on either side


def test_lerobot_dataset_viz_cli(dataset_root, rrd, tmp_path):
    cli = Path(sys.executable).with_name("lerobot-dataset-viz")
    result = subprocess.run(
        [str(cli), "--repo-id", "lfs/dmc_reacher_easy", "--root", str(dataset_root), "--episode-index", "0",
         "--save", "1", "--output-dir", str(tmp_path), "--num-workers", "0"],
        capture_output=True, text=True, timeout=120, env={**os.environ, "HF_HUB_OFFLINE": "1"},
    )
    assert result.returncode == 0, result.stderr[-3000:]
    path = tmp_path / "lfs_dmc_reacher_easy_episode_0.rrd"
    assert path.is_file()
    rows = rrd.read(path)
    assert len(rows["/observation.images.fixed"]) == 12 and len(rows["/action"]) == 12
