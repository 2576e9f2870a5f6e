"""Decoded-frame cache for LeRobot's video datasets: each video file is decoded once, whole, into a
uint8 array on disk, and frames are then read from it instead of seeking in the video.

LeRobot decodes a training sample's frame stack by seeking in the video (through torchcodec), which
costs far more than the LfS training step on a CPU. With the cache on, `DatasetReader` (LeRobot's
own dataset and loader, unchanged otherwise) gets the same frames from a memory-mapped array that
every DataLoader worker shares through the page cache. The frames are those LeRobot's torchcodec path
returns: frame index `round(timestamp * fps)` of the same decoder.

On in `lerobot train` (`frame_cache=true`, the default); for plain `lerobot-train`, set
`LFS_FRAME_CACHE=1` (the plugin reads it when LeRobot imports it). Cache files live under
`$HF_LEROBOT_HOME/lfs/frame_cache/`, named by the video file's sha256, so a changed video is
decoded again.
"""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path

import numpy as np
import torch
from lerobot.datasets import dataset_reader
from lerobot.datasets.video_utils import FrameTimestampError, decode_video_frames

from lfs_lerobot.hashing import sha256_file
from lfs_lerobot.paths import frame_cache_dir

_opened: dict[str, tuple[np.ndarray, float]] = {}
_lock = threading.Lock()


def _build(video_path: Path, target: Path) -> None:
    from torchcodec.decoders import VideoDecoder

    decoder = VideoDecoder(str(video_path), seek_mode="exact")
    count = decoder.metadata.num_frames
    first = decoder.get_frames_in_range(0, 1).data
    tmp = target.with_name(f"{target.name}.{os.getpid()}.tmp")
    frames = np.lib.format.open_memmap(tmp, mode="w+", dtype=np.uint8, shape=(count, *first.shape[1:]))
    for start in range(0, count, 256):
        stop = min(start + 256, count)
        frames[start:stop] = decoder.get_frames_in_range(start, stop).data.numpy()
    frames.flush()
    del frames
    info = {"fps": decoder.metadata.average_fps, "frames": count, "video": str(video_path)}
    target.with_suffix(".json").write_text(json.dumps(info))
    os.replace(tmp, target)  # the array appears whole or not at all; a concurrent builder writes the same


def decoded_frames(video_path: str | Path) -> tuple[np.ndarray, float]:
    """(N, C, H, W) uint8 frames of the whole video (memory-mapped) and its average fps."""
    key = str(video_path)
    with _lock:
        if key not in _opened:
            target = frame_cache_dir() / f"{sha256_file(Path(video_path))}.npy"
            if not target.is_file():
                target.parent.mkdir(parents=True, exist_ok=True)
                _build(Path(video_path), target)
            fps = json.loads(target.with_suffix(".json").read_text())["fps"]
            _opened[key] = (np.load(target, mmap_mode="r"), fps)
        return _opened[key]


def cached_decode_video_frames(
    video_path: Path | str,
    timestamps: list[float],
    tolerance_s: float,
    backend: str | None = None,
    return_uint8: bool = False,
    is_depth: bool = False,
) -> torch.Tensor:
    """`lerobot.datasets.video_utils.decode_video_frames`, served from the decoded-frame cache."""
    if is_depth:
        return decode_video_frames(video_path, timestamps, tolerance_s, backend, return_uint8, is_depth)
    frames, fps = decoded_frames(video_path)
    indices = [round(ts * fps) for ts in timestamps]
    far = [ts for ts, i in zip(timestamps, indices, strict=True)
           if not 0 <= i < len(frames) or abs(i / fps - ts) >= tolerance_s]
    if far:
        raise FrameTimestampError(f"No frame within {tolerance_s} s of timestamps {far} in {video_path}.")
    out = torch.from_numpy(frames[indices])
    return out if return_uint8 else (out / 255.0).type(torch.float32)


def enable() -> None:
    """Serve LeRobot's dataset video reads from the cache in this process (and its forked workers)."""
    dataset_reader.decode_video_frames = cached_decode_video_frames
