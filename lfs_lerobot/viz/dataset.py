"""Log LeRobot dataset episodes (and an augmentation preview of them) to Rerun."""

from __future__ import annotations

import uuid
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
import torch
from lerobot.datasets import LeRobotDataset
from lerobot.policies.factory import get_policy_class, make_policy_config
from lerobot.utils.constants import ACTION, DONE, OBS_IMAGES, OBS_STATE, REWARD, SUCCESS
from lerobot.utils.feature_utils import dataset_to_policy_features
from torch.utils.data import DataLoader, Subset

from lfs_lerobot.dataset_meta import read_metadata

BATCH_SIZE = 16  # frames decoded at a time; bounds memory for long episodes


@contextmanager
def rrd_file(path: str | Path, application_id: str) -> Iterator[rr.RecordingStream]:
    """A dedicated recording stream writing to `path`; the file is finalized on exit."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    stream = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    stream.save(path)
    try:
        yield stream
    finally:
        stream.flush()
        stream.disconnect()


def camera_name(key: str) -> str:
    return key.removeprefix(f"{OBS_IMAGES}.")


def feature_names(dataset: LeRobotDataset, key: str) -> list[str]:
    """Per-dimension names from the dataset's features, else the indices; escaped for entity paths."""
    feature = dataset.meta.features[key]
    dim = int(feature["shape"][-1])
    names = feature.get("names")
    if not (isinstance(names, list) and len(names) == dim):
        names = range(dim)
    return [rr.escape_entity_path_part(str(n)) for n in names]


def to_hwc_uint8(image: torch.Tensor) -> np.ndarray:
    """CHW float in [0, 1] (or uint8) -> HWC uint8. Rounds: truncation turns 255*(k/255) into k-1."""
    if image.dtype != torch.uint8:
        image = (image.float() * 255).round().clamp(0, 255).to(torch.uint8)
    return image.permute(1, 2, 0).cpu().numpy()


def _episode_rows(dataset: LeRobotDataset, episode: int) -> list[int]:
    ep = dataset.meta.episodes[episode]
    absolute = range(ep["dataset_from_index"], ep["dataset_to_index"])
    mapping = dataset.absolute_to_relative_idx  # set when the dataset was loaded with `episodes=`
    if mapping is None:
        return list(absolute)
    if absolute.start not in mapping:
        raise ValueError(f"Episode {episode} is not among the episodes this dataset was loaded with.")
    return [mapping[i] for i in absolute]


def _frames(dataset: LeRobotDataset, episode: int) -> Iterator[dict[str, Any]]:
    """The episode's frames in order, decoded BATCH_SIZE at a time."""
    rows = Subset(dataset, _episode_rows(dataset, episode))
    loader = DataLoader(rows, batch_size=BATCH_SIZE, num_workers=0)
    for batch in loader:
        for i in range(len(batch["index"])):
            yield {k: v[i] for k, v in batch.items()}


def _set_time(stream: rr.RecordingStream, frame: dict[str, Any]) -> None:
    stream.set_time("frame_index", sequence=int(frame["frame_index"]))
    stream.set_time("timestamp", duration=float(frame["timestamp"]))


def log_dataset_episode(dataset: LeRobotDataset, episode: int, stream: rr.RecordingStream) -> dict[str, Any]:
    """Log one episode: `camera/<cam>`, `action/<name>`, `state/<name>`, `next.*`, `task`, `summary`.

    `dataset` must be loaded without `delta_timestamps` (one frame per item).
    """
    cameras = {key: f"camera/{rr.escape_entity_path_part(camera_name(key))}"
               for key in dataset.meta.camera_keys}
    vectors = {key: (prefix, feature_names(dataset, key))
               for key, prefix in ((ACTION, "action"), (OBS_STATE, "state")) if key in dataset.meta.features}
    flags = [key for key in (REWARD, DONE, SUCCESS) if key in dataset.meta.features]
    frames, ret, success, task = 0, 0.0, False, None
    for frame in _frames(dataset, episode):
        _set_time(stream, frame)
        for key, entity in cameras.items():
            stream.log(entity, rr.Image(to_hwc_uint8(frame[key])))
        for key, (prefix, names) in vectors.items():
            for name, value in zip(names, frame[key].reshape(-1).tolist(), strict=True):
                stream.log(f"{prefix}/{name}", rr.Scalars(float(value)))
        for key in flags:
            stream.log(key, rr.Scalars(float(frame[key].reshape(-1)[0])))
        if "task" in frame and frame["task"] != task:
            task = frame["task"]
            stream.log("task", rr.TextDocument(task))
        if REWARD in frame:
            ret += float(frame[REWARD].reshape(-1)[0])
        if SUCCESS in frame:
            success = success or bool(frame[SUCCESS].reshape(-1)[0])
        frames += 1
    summary: dict[str, Any] = {"episode": episode, "frames": frames,
                               "cameras": [camera_name(key) for key in cameras],
                               "return": ret, "success": success, "task": task}
    # Our collector's own record of the episode (seed, oracle return), when this is one of ours.
    meta = read_metadata(dataset.root)
    if meta is not None and episode < len(meta.get("episodes", [])):
        recorded = meta["episodes"][episode]
        summary.update(seed=recorded.get("seed"), recorded_return=recorded.get("return"))
    text = "\n".join(f"{k}: {v}" for k, v in summary.items() if k != "cameras")
    stream.log("summary", rr.TextDocument(text), static=True)
    return summary


def save_dataset_episode(dataset: LeRobotDataset, episode: int, path: str | Path) -> Path:
    """Write one episode to an .rrd file (open it with `rerun FILE`)."""
    with rrd_file(path, f"{dataset.repo_id}/episode_{episode}") as stream:
        log_dataset_episode(dataset, episode, stream)
    return Path(path)


def log_augmentation_preview(
    dataset: LeRobotDataset,
    episode: int,
    augment: Callable[[torch.Tensor], torch.Tensor],
    stream: rr.RecordingStream,
    n_obs_steps: int = 3,
) -> dict[str, Any]:
    """Log `raw/<cam>` next to `augmented/<cam>` for every frame of an episode.

    For frame t the stack [t-n_obs_steps+1, ..., t] (clamped at the episode start) goes through
    `augment` as one (1, T, C, H, W) sample, i.e. one random draw for the whole stack, as in
    training; the last frame of the result is shown.
    """
    cams = {key: rr.escape_entity_path_part(camera_name(key)) for key in dataset.meta.camera_keys}
    stream.send_blueprint(rrb.Blueprint(rrb.Vertical(*(
        rrb.Horizontal(rrb.Spatial2DView(origin=f"raw/{c}", name=f"raw {c}"),
                       rrb.Spatial2DView(origin=f"augmented/{c}", name=f"augmented {c}"))
        for c in cams.values()))))
    history = {key: deque(maxlen=n_obs_steps) for key in cams}
    frames = 0
    for frame in _frames(dataset, episode):
        _set_time(stream, frame)
        for key, cam in cams.items():
            image, past = frame[key], history[key]
            past.extend([image] * (n_obs_steps if not past else 1))  # first frame repeats: clamping
            with torch.no_grad():
                out = augment(torch.stack(list(past))[None])[0, -1]
            stream.log(f"raw/{cam}", rr.Image(to_hwc_uint8(image)))
            stream.log(f"augmented/{cam}", rr.Image(to_hwc_uint8(out)))
        frames += 1
    return {"episode": episode, "frames": frames, "cameras": [camera_name(key) for key in cams]}


def training_augmentation(policy_fields: dict[str, Any], dataset: LeRobotDataset,
                          seed: int = 0) -> tuple[Callable[[torch.Tensor], torch.Tensor], int]:
    """A policy preset's own training-time augmentation (shift etc., then its crop) and its stack length;
    torch's generator is seeded with `seed` afterwards, so the preview is reproducible."""
    fields_ = dict(policy_fields)
    config = make_policy_config(fields_.pop("type"), device="cpu", push_to_hub=False, **fields_)
    features = dataset_to_policy_features(dataset.meta.features)
    config.input_features = {k: f for k, f in features.items() if k.startswith("observation.")}
    config.output_features = {"action": features["action"]}
    policy = get_policy_class(config.type)(config).train()
    torch.manual_seed(seed)
    return policy.augment, config.n_obs_steps
