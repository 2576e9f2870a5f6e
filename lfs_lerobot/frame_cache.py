"""Decoded-frame cache for LeRobot's video datasets: each video file is decoded once, whole, into a
uint8 array on disk, and frames are then read from it instead of seeking in the video.

LeRobot decodes a training sample's frame stack by seeking in the video (through torchcodec), which
costs far more than the LfS training step on a CPU. With the cache on, `DatasetReader` (LeRobot's
own dataset and loader, unchanged otherwise) gets the same frames from a memory-mapped array that
every DataLoader worker shares through the page cache. The frames are those LeRobot's torchcodec path
returns: frame index `round(timestamp * fps)` of the same decoder.

The same switch serves the dataset's other columns (actions, states, indices, timestamps) from
tensors held in memory (`ColumnTable`): LeRobot reads them through Arrow, row by row, and each
access copies the dataset's feature schema, which costs several times the frame reads above; and
each episode's metadata row is read from Arrow once (`EpisodeRows`), not three times per sample.
Datasets with image (not video) columns keep Arrow's reads (their decoded images would not fit).

Only what the policy reads: when the training config is one of ours (it has `read_keys`, e.g. the
frame-stack policies' camera and, with use_state, observation.state), LeRobot's dataset decodes,
caches and returns only those observation features: the other cameras' videos are never decoded,
and the other observation and `next.*` columns are neither collated nor sent from the loader's
workers. LeRobot has no switch for this; the plugin learns the keys where LeRobot's dataset factory
asks the policy config for its frame offsets (`resolve_delta_timestamps`). `LFS_READ_ALL_FEATURES=1`
reads every feature, as LeRobot does (for comparison: bench/train_loop.py).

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
from lerobot.datasets import factory as dataset_factory
from lerobot.datasets.dataset_reader import DatasetReader
from lerobot.datasets.video_utils import FrameTimestampError, decode_video_frames

from lfs_lerobot.hashing import sha256_file
from lfs_lerobot.paths import frame_cache_dir

# (path, inode, mtime, size) -> the video's frames: a video replaced at the same path (re-encoded) is
# looked up again, by its new sha256, in this process too.
_opened: dict[tuple[str, int, int, int], tuple[np.ndarray, float]] = {}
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
    sidecar = target.with_suffix(".json")
    tmp_sidecar = sidecar.with_name(f"{sidecar.name}.{os.getpid()}.tmp")
    tmp_sidecar.write_text(json.dumps(info))
    # Sidecar first, then the array: each appears whole or not at all, and an array implies its
    # sidecar; a concurrent builder writes the same bytes.
    os.replace(tmp_sidecar, sidecar)
    os.replace(tmp, target)


def decoded_frames(video_path: str | Path) -> tuple[np.ndarray, float]:
    """(N, C, H, W) uint8 frames of the whole video (memory-mapped) and its average fps."""
    stat = os.stat(video_path)
    key = (str(video_path), stat.st_ino, stat.st_mtime_ns, stat.st_size)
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


class _Column:
    def __init__(self, values: torch.Tensor):
        self._values = values

    def __getitem__(self, rows: int | list[int]):
        return self._values[rows] if isinstance(rows, int) else self._values[rows].unbind(0)

    def __len__(self) -> int:
        return len(self._values)


class ColumnTable:
    """A loaded hf dataset's columns as in-memory tensors, indexed the way `DatasetReader` indexes
    the hf dataset (`[row]` -> dict of tensors, `[rows]` -> dict of tensor sequences, `[column]`),
    with the values its torch transform returns; anything else goes to the hf dataset.
    `keep(column)` false: the column is left out."""

    def __init__(self, hf_dataset, keep=lambda column: True):
        self._source = hf_dataset
        whole = hf_dataset.select_columns([c for c in hf_dataset.column_names if keep(c)])[:]
        self._columns = {key: torch.stack(list(values)) for key, values in whole.items()}

    def __getitem__(self, key: int | list[int] | str):
        if isinstance(key, str):
            return _Column(self._columns[key])
        if isinstance(key, int):
            return {name: values[key] for name, values in self._columns.items()}
        return {name: values[key].unbind(0) for name, values in self._columns.items()}

    def __len__(self) -> int:
        return len(self._source)

    def __getattr__(self, name: str):
        return getattr(self._source, name)


class EpisodeRows:
    """The episodes metadata table (an hf dataset) with each row read once: every sample looks its
    episode up three times (its bounds, its video file, its video's start), each an Arrow row read
    that converts all of the episode's statistics columns."""

    def __init__(self, episodes):
        self._source = episodes
        self._rows: dict[int, dict] = {}

    def __getitem__(self, key):
        if not isinstance(key, int) or key < 0:
            return self._source[key]
        if key not in self._rows:
            self._rows[key] = self._source[key]
        return self._rows[key]

    def __len__(self) -> int:
        return len(self._source)

    def __getattr__(self, name: str):
        return getattr(self._source, name)


class _MetaView:
    """A dataset's metadata as its reader sees it: only the cameras in `keep` (the rest delegated)."""

    def __init__(self, meta, keep: set[str]):
        self._source = meta
        self.video_keys = [k for k in meta.video_keys if k in keep]
        self.camera_keys = [k for k in meta.camera_keys if k in keep]

    def __getattr__(self, name: str):
        return getattr(self._source, name)


# The observation features the policy of this process reads (None: all); set where LeRobot's dataset
# factory asks the policy config for its frame offsets, before the loader's workers fork.
_read_keys: set[str] | None = None
# Columns every sample needs, whatever the policy reads (indices, time, task).
_BOOKKEEPING = {"action", "timestamp", "frame_index", "episode_index", "index", "task_index"}
_plain_resolve_delta_timestamps = dataset_factory.resolve_delta_timestamps


def _read(key: str) -> bool:
    return _read_keys is None or key in _read_keys or key in _BOOKKEEPING \
        or not key.startswith(("observation.", "next."))


def _resolve_delta_timestamps(cfg, ds_meta):
    """LeRobot's, limited to the observation features the policy config reads (`read_keys`)."""
    global _read_keys
    read_keys = getattr(cfg, "read_keys", None)
    every = not callable(read_keys) or os.environ.get("LFS_READ_ALL_FEATURES") == "1"
    _read_keys = None if every else set(read_keys(ds_meta.features))
    deltas = _plain_resolve_delta_timestamps(cfg, ds_meta)
    return None if deltas is None else {k: v for k, v in deltas.items() if _read(k)} or None


_plain_get_item = DatasetReader.get_item


def _get_item_from_tables(reader: DatasetReader, idx):
    meta = reader._meta
    if meta.episodes is not None and not isinstance(meta.episodes, EpisodeRows):
        meta.episodes = EpisodeRows(meta.episodes)
    if reader.hf_dataset is not None and not isinstance(reader.hf_dataset, ColumnTable) \
            and not meta.image_keys:
        reader.hf_dataset = ColumnTable(reader.hf_dataset, keep=_read)
        if _read_keys is not None:
            reader._meta = _MetaView(meta, {k for k in meta.video_keys if _read(k)})
    return _plain_get_item(reader, int(idx) if isinstance(idx, (np.integer, torch.Tensor)) else idx)


def enable() -> None:
    """Serve LeRobot's dataset reads (video frames and the other columns) from the caches in this
    process and its forked workers, limited to what the policy reads."""
    dataset_reader.decode_video_frames = cached_decode_video_frames
    dataset_factory.resolve_delta_timestamps = _resolve_delta_timestamps
    DatasetReader.get_item = _get_item_from_tables


def disable() -> None:
    """LeRobot's own reads again (datasets already read keep their column tables)."""
    global _read_keys
    dataset_reader.decode_video_frames = decode_video_frames
    dataset_factory.resolve_delta_timestamps = _plain_resolve_delta_timestamps
    DatasetReader.get_item = _plain_get_item
    _read_keys = None
