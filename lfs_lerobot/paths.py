"""Every folder this package keeps under `$HF_LEROBOT_HOME/lfs/`:

    <dataset preset>[-<overrides>]/   datasets (`lerobot collect`, `lerobot record`)
    oracles/<kind>/                   oracle weights: downloaded (dapg) or trained on first use (sac)
    encoder_weights/                  published pre-trained encoder checkpoints
    feature_cache/                    frozen-encoder features of a dataset
    frame_cache/                      decoded video frames of a dataset (lfs_lerobot/frame_cache.py)
    fingerprints/                     each dataset file's sha256, memoized (lfs_lerobot/fingerprint.py)

`HF_LEROBOT_HOME` is read at every call, so a script or a test may point it elsewhere.
"""

from __future__ import annotations

import os
from pathlib import Path


def lerobot_home() -> Path:
    """`$HF_LEROBOT_HOME`; unset: LeRobot's default (`$HF_HOME/lerobot`)."""
    if "HF_LEROBOT_HOME" in os.environ:
        return Path(os.environ["HF_LEROBOT_HOME"]).expanduser()
    from lerobot.utils.constants import HF_LEROBOT_HOME  # deferred: lerobot.utils imports torch (seconds)

    return Path(HF_LEROBOT_HOME).expanduser()


def lfs_home() -> Path:
    return lerobot_home() / "lfs"


def dataset_dir(folder: str) -> Path:
    """A dataset's default folder; `folder` is the preset's name plus its overrides' suffix."""
    return lfs_home() / folder


def oracle_dir(kind: str) -> Path:
    return lfs_home() / "oracles" / kind


def encoder_weights_dir() -> Path:
    return lfs_home() / "encoder_weights"


def feature_cache_dir() -> Path:
    return lfs_home() / "feature_cache"


def frame_cache_dir() -> Path:
    return lfs_home() / "frame_cache"


def fingerprint_dir() -> Path:
    return lfs_home() / "fingerprints"
