"""The decoded-frame cache gives LeRobot's dataset the frames its own video decoding gives."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import torch
from lerobot.datasets import LeRobotDataset, dataset_reader, video_utils
from lerobot.datasets.dataset_reader import DatasetReader

from lfs_lerobot import frame_cache

CAMERA = "observation.images.fixed"


@pytest.fixture
def cache_home(tmp_path, monkeypatch):
    """The cache off (LeRobot's own reads, even where `LFS_FRAME_CACHE=1` had the plugin turn it on at
    import) and empty; whatever was set before is restored afterwards."""
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))
    monkeypatch.delenv("LFS_FRAME_CACHE", raising=False)
    monkeypatch.setattr(frame_cache, "_opened", {})
    monkeypatch.setattr(dataset_reader, "decode_video_frames", dataset_reader.decode_video_frames)
    monkeypatch.setattr(DatasetReader, "get_item", DatasetReader.get_item)
    frame_cache.disable()
    return tmp_path


def assert_lerobots_own_reads() -> None:
    """The baseline: LeRobot's video decoding and its item reads, not the cache's."""
    assert dataset_reader.decode_video_frames is video_utils.decode_video_frames
    assert video_utils.decode_video_frames.__module__ == "lerobot.datasets.video_utils"
    assert DatasetReader.get_item.__module__ == "lerobot.datasets.dataset_reader"


def all_items(root, **dataset_options) -> list[dict]:
    ds = LeRobotDataset("lfs/dmc_reacher_easy", root=root, **dataset_options)
    return [ds[i] for i in range(len(ds))]


@pytest.mark.parametrize("return_uint8", [False, True])
def test_cached_frames_equal_lerobots_video_decoding(tiny_reacher_dataset, cache_home, return_uint8):
    stack = {CAMERA: [-2 / 25, -1 / 25, 0.0]}  # a frame stack, padded at episode starts
    options = {"delta_timestamps": stack, "return_uint8": return_uint8}
    assert_lerobots_own_reads()
    decoded = all_items(tiny_reacher_dataset, **options)
    assert not (cache_home / "lfs" / "frame_cache").exists()  # nothing read through the cache
    frame_cache.enable()
    cached = all_items(tiny_reacher_dataset, **options)
    for plain, fast in zip(decoded, cached, strict=True):
        assert fast[CAMERA].dtype == plain[CAMERA].dtype
        assert torch.equal(fast[CAMERA], plain[CAMERA])
        assert torch.equal(fast[f"{CAMERA}_is_pad"], plain[f"{CAMERA}_is_pad"])
    assert len(list((cache_home / "lfs" / "frame_cache").glob("*.npy"))) == 1  # one video file


@pytest.mark.parametrize("episodes", [None, [1]])
def test_every_column_equals_lerobots_arrow_reads(tiny_reacher_dataset, cache_home, episodes):
    """With the cache on, every key of every item (actions chunked across the episode's end, indices,
    timestamps, padding flags, the task) is what LeRobot's own reads give, with the same dtype."""
    options = {"delta_timestamps": {CAMERA: [-2 / 25, 0.0], "action": [-1 / 25, 0.0, 1 / 25, 2 / 25]},
               "episodes": episodes}
    assert_lerobots_own_reads()
    plain = all_items(tiny_reacher_dataset, **options)
    frame_cache.enable()
    fast = all_items(tiny_reacher_dataset, **options)
    assert len(fast) == len(plain) > 0
    assert any(item["action_is_pad"].any() for item in plain)  # the chunk crosses an episode's end
    for expected, got in zip(plain, fast, strict=True):
        assert expected.keys() == got.keys()
        for key, value in expected.items():
            if isinstance(value, torch.Tensor):
                assert got[key].dtype == value.dtype and got[key].shape == value.shape, key
                assert torch.equal(got[key], value), key
            else:
                assert got[key] == value, key


def test_plugin_enables_the_cache_only_when_asked():
    probe = ("import lerobot_policy_lfs; from lerobot.datasets import dataset_reader; "
             "print(dataset_reader.decode_video_frames.__module__)")
    for value, module in (("1", "lfs_lerobot.frame_cache"), ("0", "lerobot.datasets.video_utils")):
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True,
                             env={**os.environ, "LFS_FRAME_CACHE": value})
        assert out.stdout.strip() == module
