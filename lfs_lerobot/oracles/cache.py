"""Oracles trained here on first use (SAC): one cache for their weights.

Weights live under `$HF_LEROBOT_HOME/lfs/oracles/<kind>/<task>-<settings hash>.pt`, keyed by every
setting that shapes them, written atomically (the cache only ever holds complete files) and read
back with `weights_only=True`.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from lfs_lerobot.hashing import sha256_json
from lfs_lerobot.paths import oracle_dir


def cache_path(kind: str, settings: dict[str, Any], suffix: str = ".pt") -> Path:
    """`$HF_LEROBOT_HOME/lfs/oracles/<kind>/<task>-<hash of settings><suffix>`."""
    return oracle_dir(kind) / f"{settings['task']}-{sha256_json(settings)[:12]}{suffix}"


def save_atomically(content: dict[str, Any], path: Path) -> None:
    """Readers (and a process killed mid-write) only ever see a complete file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(content, tmp)
    os.replace(tmp, path)


def cached_weights(kind: str, settings: dict[str, Any], train: Callable[[], dict[str, Any]]) -> Path:
    """The cached file for these settings, trained (`train()` -> what to save) when missing."""
    path = cache_path(kind, settings)
    if not path.is_file():
        save_atomically({**train(), "settings": settings}, path)
    return path

