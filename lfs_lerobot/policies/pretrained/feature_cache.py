"""Feature cache of a frozen encoder: every frame of a dataset embedded once, reused across runs and seeds.

`<cache_dir>/<key>/features.safetensors` holds `features` (frames, D) in dataset frame-index order, and
`manifest.json` the key's fields and the sha256 of that file. The key hashes the encoder's identity
(registry.PretrainedEncoder.cache_identity: its `encoder=` string, the sha256 of its weights, and for
timm / hf / factory encoders its source, feature size, library version or code hash), its
preprocessing, the camera and the dataset's content fingerprint (a hash of
every meta, data and video file: lfs_lerobot/fingerprint.py, memoized beside the cache), so any change lands
in another folder (a miss); a folder whose manifest or content hash does not check out is rebuilt.
Reading and building hold a lock file beside the folder (`.<key>.lock`), so processes that need the
same cache at once (the ranks of `accelerate launch`, parallel runs of a study) embed it once: the
others wait and then read it. The lock is the OS's (released when its process dies, even by kill -9).
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from filelock import FileLock, Timeout
from lerobot.datasets import LeRobotDataset
from safetensors.torch import load_file, save_file
from torch import nn
from tqdm import tqdm

from lfs_lerobot.fingerprint import dataset_fingerprint
from lfs_lerobot.hashing import sha256_file, sha256_json
from lfs_lerobot.paths import feature_cache_dir
from lfs_lerobot.policies.frame_stack.frames import square_frames

CACHE_VERSION = 1
FEATURES_FILE, MANIFEST_FILE = "features.safetensors", "manifest.json"




def cache_key(fields: dict[str, Any]) -> str:
    return sha256_json(fields)[:24]


@dataclass
class FeatureCache:
    features: torch.Tensor  # (frames, D), row = dataset frame index
    episode_from: torch.Tensor  # (episodes,) first frame index of each episode
    episode_to: torch.Tensor  # (episodes,) one past its last
    path: Path
    hit: bool  # loaded from disk (True) or embedded now (False)

    def to(self, device: torch.device) -> FeatureCache:
        if self.features.device == device:
            return self
        return FeatureCache(self.features.to(device), self.episode_from.to(device),
                            self.episode_to.to(device), self.path, self.hit)

    def lookup(self, index: torch.Tensor, episode_index: torch.Tensor, offsets: list[int]) -> torch.Tensor:
        """(B, T, D) features of frames index + offsets, clamped to the episode as LeRobot's reader does."""
        rows = index.long()[:, None] + torch.tensor(offsets, device=index.device)[None]
        ep = episode_index.long()
        rows = torch.maximum(torch.minimum(rows, self.episode_to[ep, None] - 1), self.episode_from[ep, None])
        return self.features[rows]


def episode_bounds(meta) -> tuple[torch.Tensor, torch.Tensor]:
    episodes = meta.episodes
    index = torch.tensor(episodes["episode_index"])
    start, end = torch.zeros(int(index.max()) + 1, dtype=torch.long), torch.zeros(int(index.max()) + 1,
                                                                                  dtype=torch.long)
    start[index] = torch.tensor(episodes["dataset_from_index"])
    end[index] = torch.tensor(episodes["dataset_to_index"])
    return start, end


def _read(folder: Path, fields: dict[str, Any], frames: int) -> torch.Tensor | None:
    """The stored features if the folder is complete and intact, else None (with the reason logged)."""
    try:
        manifest = json.loads((folder / MANIFEST_FILE).read_text())
        if manifest["fields"] != json.loads(json.dumps(fields)):
            raise ValueError("manifest key fields differ")
        if sha256_file(folder / FEATURES_FILE) != manifest["sha256"]:
            raise ValueError("content hash mismatch")
        features = load_file(folder / FEATURES_FILE)["features"]
        if features.shape != (frames, manifest["dim"]):
            raise ValueError(f"shape {tuple(features.shape)} != ({frames}, {manifest['dim']})")
        return features
    except FileNotFoundError:
        return None
    except Exception as error:  # damaged in any way: rebuild
        logging.warning("Feature cache %s is damaged (%s); rebuilding it.", folder, error)
        return None


@torch.no_grad()
def embed_dataset(meta, camera: str, encoder: nn.Module, batch_size: int,
                  side: int | None = None) -> torch.Tensor:
    """Every frame of `camera`, in frame-index order, squared to `side` (frame_stack/frames.py, as the
    policy's preprocessor does) and through `encoder` (kept in eval mode)."""
    dataset = LeRobotDataset(meta.repo_id, root=meta.root)  # current frame only, every episode
    loader = torch.utils.data.DataLoader(dataset, batch_size=batch_size, shuffle=False, num_workers=0)
    device = next(encoder.parameters()).device
    was_training = encoder.training
    encoder.eval()
    features: torch.Tensor | None = None
    desc = f"Embedding {meta.total_frames} frames for the feature cache"
    for batch in tqdm(loader, desc=desc, unit="batch"):
        frames = batch[camera].to(device)
        out = encoder(square_frames(frames, side) if side else frames).float().cpu()
        if features is None:
            features = torch.full((meta.total_frames, out.shape[1]), float("nan"))
        features[batch["index"].long()] = out
    encoder.train(was_training)
    assert features is not None and not features.isnan().any(), "some frames were not embedded"
    return features


def _write(folder: Path, fields: dict[str, Any], features: torch.Tensor) -> None:
    """Written beside the final folder and renamed into place: a crash never leaves a half cache."""
    tmp = folder.with_name(f".{folder.name}.tmp{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    save_file({"features": features.contiguous()}, tmp / FEATURES_FILE)
    manifest = {"key": folder.name, "fields": fields, "dim": features.shape[1], "frames": features.shape[0],
                "sha256": sha256_file(tmp / FEATURES_FILE)}
    (tmp / MANIFEST_FILE).write_text(json.dumps(manifest, indent=2))
    shutil.rmtree(folder, ignore_errors=True)
    os.replace(tmp, folder)


def load_or_build(meta, camera: str, encoder: nn.Module, identity: dict[str, Any],
                  cache_dir: Path | None = None, batch_size: int = 64,
                  side: int | None = None) -> FeatureCache:
    """The cache for (encoder identity, camera, dataset `meta`): read it, or embed the dataset, store it.
    `side`: frames are first squared to it (frame_stack/frames.py); None embeds them as they are."""
    memo = cache_dir / ".fingerprints" if cache_dir else None  # None: $HF_LEROBOT_HOME/lfs/fingerprints
    fields = {"version": CACHE_VERSION, **identity, "camera": camera, "frames": meta.total_frames,
              "dataset": dataset_fingerprint(Path(meta.root), memo), **({"side": side} if side else {})}
    folder = (cache_dir or feature_cache_dir()) / cache_key(fields)
    folder.parent.mkdir(parents=True, exist_ok=True)
    lock = FileLock(folder.with_name(f".{folder.name}.lock"))
    try:
        lock.acquire(timeout=0)
    except Timeout:
        logging.info("Feature cache %s is being built by another process; waiting for it.", folder)
        lock.acquire()
    try:
        features = _read(folder, fields, meta.total_frames)
        hit = features is not None
        if features is None:
            features = embed_dataset(meta, camera, encoder, batch_size, side)
            _write(folder, fields, features)
    finally:
        lock.release()
    logging.info("Feature cache %s: %s", "hit" if hit else "built", folder)
    start, end = episode_bounds(meta)
    return FeatureCache(features, start, end, folder, hit)
