"""Feature cache on a real LeRobot dataset: miss -> hit, invalidation on every key field, damage
detection, frame stacks equal to LeRobot's own reader, and a frozen policy training on it."""

from __future__ import annotations

import hashlib
import json
import logging
import multiprocessing
import shutil
from pathlib import Path

import pytest
import torch
from lerobot.datasets import LeRobotDataset, LeRobotDatasetMetadata
from lerobot.datasets.factory import resolve_delta_timestamps
from lerobot.policies.factory import make_policy, make_policy_config, make_pre_post_processors
from torch import nn

import lerobot_policy_lfs  # noqa: F401  (import = registration)
from lfs_lerobot.policies.pretrained.feature_cache import FEATURES_FILE, MANIFEST_FILE, load_or_build

REPO, CAMERA = "lfs/dmc_reacher_easy", "observation.images.fixed"
IDENTITY = {"encoder": "tiny", "weights_sha256": "a" * 64, "preprocessing": {"crop": 32}}


def tiny_encoder(seed: int = 0) -> nn.Module:
    torch.manual_seed(seed)
    return nn.Sequential(nn.Conv2d(3, 4, 4, stride=4), nn.Flatten()).eval()  # 32 px -> 256-d


@pytest.fixture
def meta(tiny_reacher_dataset):
    return LeRobotDatasetMetadata(REPO, root=tiny_reacher_dataset)


def test_miss_then_hit_with_every_frame_embedded(meta, tmp_path):
    encoder = tiny_encoder()
    first = load_or_build(meta, CAMERA, encoder, IDENTITY, tmp_path, batch_size=5)
    assert not first.hit and first.features.shape == (meta.total_frames, 256)
    assert {p.name for p in first.path.iterdir()} == {FEATURES_FILE, MANIFEST_FILE}
    second = load_or_build(meta, CAMERA, encoder, IDENTITY, tmp_path)
    assert second.hit and second.path == first.path and torch.equal(second.features, first.features)
    dataset = LeRobotDataset(REPO, root=meta.root)
    with torch.no_grad():
        for i in (0, 11, 12, meta.total_frames - 1):
            item = dataset[i]
            assert torch.allclose(first.features[item["index"]], encoder(item[CAMERA][None])[0], atol=1e-6)


def test_stacks_match_lerobots_reader_at_episode_bounds(meta, tmp_path):
    encoder = tiny_encoder()
    cache = load_or_build(meta, CAMERA, encoder, IDENTITY, tmp_path)
    offsets = [-2, -1, 0]
    stacked = LeRobotDataset(REPO, root=meta.root, delta_timestamps={CAMERA: [o / meta.fps for o in offsets]})
    items = [stacked[i] for i in (0, 1, 5, 11, 12, 13, 23)]  # episodes are 12 frames: starts and ends
    index = torch.stack([it["index"] for it in items])
    episode = torch.stack([it["episode_index"] for it in items])
    with torch.no_grad():
        expected = torch.stack([encoder(it[CAMERA]) for it in items])  # LeRobot clamps at the episode start
    assert torch.allclose(cache.lookup(index, episode, offsets), expected, atol=1e-6)


def test_any_key_change_is_a_miss(meta, tmp_path, tiny_reacher_dataset):
    base = load_or_build(meta, CAMERA, tiny_encoder(), IDENTITY, tmp_path)
    changes = [{**IDENTITY, "weights_sha256": "b" * 64}, {**IDENTITY, "preprocessing": {"crop": 28}},
               {**IDENTITY, "encoder": "other"}]
    folders = {base.path}
    for identity in changes:
        cache = load_or_build(meta, CAMERA, tiny_encoder(), identity, tmp_path)
        assert not cache.hit
        folders.add(cache.path)
    copy = shutil.copytree(tiny_reacher_dataset, tmp_path / "copy")
    assert load_or_build(LeRobotDatasetMetadata(REPO, root=copy), CAMERA, tiny_encoder(), IDENTITY,
                         tmp_path).hit  # same content elsewhere: same fingerprint
    stats_file = copy / "meta" / "stats.json"
    stats = json.loads(stats_file.read_text())
    stats_file.write_text(json.dumps(stats, indent=1))  # the same content written otherwise: the same key
    assert load_or_build(LeRobotDatasetMetadata(REPO, root=copy), CAMERA, tiny_encoder(), IDENTITY,
                         tmp_path).hit
    stats["action"]["mean"][0] += 0.5  # other normalization statistics: another dataset
    stats_file.write_text(json.dumps(stats))
    copy_meta = LeRobotDatasetMetadata(REPO, root=copy)
    changed = load_or_build(copy_meta, CAMERA, tiny_encoder(), IDENTITY, tmp_path)
    assert not changed.hit and changed.path not in folders
    assert len(folders) == 4


@pytest.mark.parametrize("damage", ["flip", "truncate", "no_manifest", "bad_manifest"])
def test_a_damaged_cache_is_detected_and_rebuilt(meta, tmp_path, damage, caplog):
    cache = load_or_build(meta, CAMERA, tiny_encoder(), IDENTITY, tmp_path)
    features = cache.path / FEATURES_FILE
    data = bytearray(features.read_bytes())
    if damage == "flip":
        data[-5] ^= 0xFF
        features.write_bytes(bytes(data))
    elif damage == "truncate":
        features.write_bytes(bytes(data[: len(data) // 2]))
    elif damage == "no_manifest":
        (cache.path / MANIFEST_FILE).unlink()
    else:
        (cache.path / MANIFEST_FILE).write_text("{not json")
    with caplog.at_level(logging.WARNING):
        rebuilt = load_or_build(meta, CAMERA, tiny_encoder(), IDENTITY, tmp_path)
    assert not rebuilt.hit and torch.equal(rebuilt.features, cache.features)
    assert load_or_build(meta, CAMERA, tiny_encoder(), IDENTITY, tmp_path).hit
    if damage != "no_manifest":
        assert "damaged" in caplog.text


def test_frozen_policy_trains_on_cached_features_in_lerobots_batches(meta, tmp_path):
    """The batch LeRobot's training loop builds (current frame + index) -> the cached stack, equal to
    encoding the stacked frames; only the head learns."""
    cfg = make_policy_config("r3m", device="cpu", push_to_hub=False, random_weights=True, resize_size=32,
                             crop_size=32, feature_cache_dir=str(tmp_path))
    policy = make_policy(cfg, ds_meta=meta)
    pre, _ = make_pre_post_processors(cfg, dataset_stats=meta.stats)
    assert resolve_delta_timestamps(cfg, meta) is None  # only the current frame is decoded
    loader = torch.utils.data.DataLoader(LeRobotDataset(REPO, root=meta.root), batch_size=6, shuffle=True)
    batch = pre(next(iter(loader)))
    assert batch[CAMERA].dim() == 4 and "index" in batch
    policy.train()
    with torch.no_grad():
        cached = policy.features(batch)
    assert policy._cache is not None and not policy._cache.hit
    deltas = {CAMERA: [-2 / meta.fps, -1 / meta.fps, 0]}
    stacked = LeRobotDataset(REPO, root=meta.root, delta_timestamps=deltas)
    frames = torch.stack([stacked[int(i)][CAMERA] for i in batch["index"]])
    with torch.no_grad():
        assert torch.allclose(cached, policy.encode(frames), atol=1e-4)
    encoder = {k: v.clone() for k, v in policy.encoder.state_dict().items()}
    optimizer = torch.optim.Adam(policy.get_optim_params(), lr=1e-3)
    loss, _ = policy(batch)
    loss.backward()
    optimizer.step()
    assert all(torch.equal(v, policy.encoder.state_dict()[k]) for k, v in encoder.items())
    again = make_policy(cfg, ds_meta=meta)  # another run / seed: the same encoder finds the stored features
    again.load_state_dict(policy.state_dict())
    again.features(batch)
    assert again._cache.hit


def _build_in_another_process(root: str, cache_dir: str, start, results) -> None:
    start.wait()
    cache = load_or_build(LeRobotDatasetMetadata(REPO, root=root), CAMERA, tiny_encoder(), IDENTITY,
                          Path(cache_dir), batch_size=2)
    results.put((cache.hit, str(cache.path), cache.features.numpy()))


@pytest.mark.slow
def test_two_processes_building_the_same_cache_at_once_embed_it_once(meta, tmp_path):
    """As the ranks of `accelerate launch` do: one embeds, the other waits and reads it."""
    context = multiprocessing.get_context("spawn")
    start, results = context.Event(), context.Queue()
    workers = [context.Process(target=_build_in_another_process,
                               args=(str(meta.root), str(tmp_path), start, results)) for _ in range(2)]
    for worker in workers:
        worker.start()
    start.set()
    got = [results.get(timeout=300) for _ in workers]
    for worker in workers:
        worker.join(timeout=60)
        assert worker.exitcode == 0
    assert sorted(hit for hit, _, _ in got) == [False, True]  # embedded once
    assert got[0][1] == got[1][1] and (got[0][2] == got[1][2]).all()
    assert [p.name for p in tmp_path.iterdir() if not p.name.startswith(".")] == [Path(got[0][1]).name]
    expected = load_or_build(meta, CAMERA, tiny_encoder(), IDENTITY, tmp_path)
    assert expected.hit and torch.equal(expected.features, torch.from_numpy(got[0][2]))


def _same_size_edit(path: Path, old: bytes, new: bytes) -> None:
    data = path.read_bytes()
    assert len(old) == len(new) and data.count(old) >= 1
    path.write_bytes(data.replace(old, new, 1))


def test_the_key_follows_the_content_so_a_same_size_edit_of_data_or_video_is_a_miss(meta, tmp_path,
                                                                                      tiny_reacher_dataset):
    """Edits that keep every file's size and leave it readable: the mp4's ftyp minor version and the
    parquet footer's writer string. Names and sizes alone would have reused the stale features."""
    copy = shutil.copytree(tiny_reacher_dataset, tmp_path / "copy")
    copy_meta = LeRobotDatasetMetadata(REPO, root=copy)
    cache_dir = tmp_path / "cache"
    base = load_or_build(copy_meta, CAMERA, tiny_encoder(), IDENTITY, cache_dir)
    assert load_or_build(copy_meta, CAMERA, tiny_encoder(), IDENTITY, cache_dir).hit
    memo = json.loads(next((cache_dir / ".fingerprints").iterdir()).read_text())  # hashed once, stored
    for rel, (size, _, _, sha) in memo.items():
        content = (copy / rel).read_bytes()
        assert size == len(content)
        if not rel.endswith(".json"):  # JSON is hashed in its canonical form (tests/test_collect.py)
            assert sha == hashlib.sha256(content).hexdigest()
    video = copy / "videos" / "observation.images.fixed" / "chunk-000" / "file-000.mp4"
    data = copy / "data" / "chunk-000" / "file-000.parquet"
    assert {p.relative_to(copy).as_posix() for p in (video, data)} <= set(memo)

    seen = {base.path}
    for path, old, new in ((video, b"isom\x00\x00\x02\x00", b"isom\x00\x00\x02\x01"),
                           (data, b"parquet-cpp-arrow version ", b"parquet-cpp-arrow Version ")):
        size = path.stat().st_size
        _same_size_edit(path, old, new)
        assert path.stat().st_size == size
        edited = load_or_build(LeRobotDatasetMetadata(REPO, root=copy), CAMERA, tiny_encoder(), IDENTITY,
                               cache_dir)
        assert not edited.hit and edited.path not in seen
        assert torch.equal(edited.features, base.features)  # re-embedded: the frames themselves are the same
        seen.add(edited.path)
