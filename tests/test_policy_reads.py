"""Only what the policy reads: on a two-camera Adroit pen dataset, a policy reading one camera gets that
camera's frames exactly as LeRobot's own reads give them, the other camera is neither decoded nor cached
nor returned, its config lists its camera alone, and its evaluation renders that camera only, with the
same per-seed returns as an evaluation rendering both."""

from __future__ import annotations

import json

import pytest
import torch
from lerobot.configs.policies import PreTrainedConfig
from lerobot.datasets import LeRobotDataset, dataset_reader, video_utils
from lerobot.datasets import factory as dataset_factory
from lerobot.datasets.dataset_reader import DatasetReader
from support import dapg_file

from lfs_lerobot import frame_cache
from lfs_lerobot.cli import main
from lfs_lerobot.dataset_meta import read_metadata
from lfs_lerobot.evaluation import Evaluator, env_for_policy, policy_cameras
from lfs_lerobot.plugin import register_all

pytestmark = pytest.mark.slow
CAMERAS = ("observation.images.fixed", "observation.images.vil_camera")


@pytest.fixture(scope="module")
def pen(tmp_path_factory):
    """2 successful episodes x 100 frames of 32x32 pen, both cameras (fast rendering, as the evaluations
    then render too: which cameras are read and rendered is tested here, not how)."""
    root = tmp_path_factory.mktemp("pen") / "pen"
    assert main(["collect", "dataset=adroit_pen", "episodes=2", "seed=6", "image_size=32", "workers=1",
                 "render_quality=fast", f"root={root}", f"oracle_path={dapg_file('pen')}"]) == 0
    return root


@pytest.fixture
def lerobots_own_reads(tmp_path, monkeypatch):
    """LeRobot's own reads now, whatever an earlier test in this process left enabled; the state before
    is restored afterwards."""
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))
    monkeypatch.delenv("LFS_READ_ALL_FEATURES", raising=False)
    monkeypatch.setattr(frame_cache, "_opened", {})
    monkeypatch.setattr(frame_cache, "_read_keys", None)
    monkeypatch.setattr(dataset_reader, "decode_video_frames", dataset_reader.decode_video_frames)
    monkeypatch.setattr(dataset_factory, "resolve_delta_timestamps", dataset_factory.resolve_delta_timestamps)
    monkeypatch.setattr(DatasetReader, "get_item", DatasetReader.get_item)
    frame_cache.disable()
    assert dataset_reader.decode_video_frames is video_utils.decode_video_frames  # LeRobot's decoder
    assert dataset_factory.resolve_delta_timestamps is frame_cache._plain_resolve_delta_timestamps
    return tmp_path / "lfs" / "frame_cache"


def items(root, config) -> list[dict]:
    """Every sample as lerobot-train's dataset factory builds it for `config` (its frame offsets)."""
    meta = LeRobotDataset("lfs/adroit_pen", root=root).meta
    deltas = dataset_factory.resolve_delta_timestamps(config, meta)
    dataset = LeRobotDataset("lfs/adroit_pen", root=root, delta_timestamps=deltas, return_uint8=True)
    return [dataset[i] for i in range(0, len(dataset), 7)]


@pytest.mark.parametrize("camera", ["fixed", "vil_camera"])
def test_the_loader_returns_the_policys_camera_alone_with_lerobots_frames(pen, lerobots_own_reads, camera):
    register_all()
    config = PreTrainedConfig.get_choice_class("lfs_aug")(image_key=camera)
    plain = items(pen, config)
    frame_cache.enable()
    fast = items(pen, config)
    key, other = (c for c in sorted(CAMERAS, key=lambda c: not c.endswith(f".{camera}")))
    for expected, got in zip(plain, fast, strict=True):
        assert torch.equal(got[key], expected[key]) and got[key].shape == (3, 3, 32, 32)
        assert torch.equal(got[f"{key}_is_pad"], expected[f"{key}_is_pad"])
        assert torch.equal(got["action"], expected["action"]) and got["index"] == expected["index"]
        assert other in expected and other not in got and f"{other}_is_pad" not in got
        for unread in ("observation.state", "observation.environment_state", "next.reward", "next.success"):
            assert unread in expected and unread not in got
    videos = {json.loads(p.read_text())["video"] for p in lerobots_own_reads.glob("*.json")}
    assert videos and all(f"/{key}/" in v for v in videos)  # the other camera's video never decoded


def test_use_state_keeps_the_state(pen, lerobots_own_reads):
    register_all()
    config = PreTrainedConfig.get_choice_class("lfs")(use_state=True)
    frame_cache.enable()
    (item, *_) = items(pen, config)
    assert {"observation.images.fixed", "observation.state"} <= item.keys()
    assert "observation.images.vil_camera" not in item and "observation.environment_state" not in item


def test_training_and_evaluation_use_the_policys_camera_only(pen, tmp_path):
    run = tmp_path / "run"
    assert main(["train", "policy=lfs", "dataset=adroit_pen", f"root={pen}", "camera=vil_camera", "steps=2",
                 "batch_size=4", "num_workers=0", f"output_dir={run}", "device=cpu", "protocol=final",
                 "eval_episodes=2"]) == 0
    model = run / "checkpoints" / "last" / "pretrained_model"
    config = json.loads((model / "config.json").read_text())
    assert list(config["input_features"]) == ["observation.images.vil_camera"]
    assert policy_cameras(model) == ["vil_camera"]
    env = read_metadata(pen)["env"]
    assert env["cameras"] == ["fixed", "vil_camera"]
    assert env_for_policy(env, model)["cameras"] == ["vil_camera"]
    # lerobot train evaluated with the policy's camera rendered alone; rendering both (as many envs at
    # once as it steps) gives the same returns
    with Evaluator(env, episodes=2, seed=1000) as evaluator:
        both = [e["sum_reward"] for e in evaluator.evaluate(model)["per_episode"]]
    protocol = json.loads((run / "protocol.json").read_text())
    assert protocol["evaluations"][0]["return"] == pytest.approx(sum(both) / 2, rel=1e-12)
