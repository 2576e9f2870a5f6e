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
from lfs_lerobot.presets import UserError


class DamagedCacheError(UserError):
    """A cached oracle file that cannot be read back."""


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


def load_cached(path: Path) -> dict[str, Any]:
    """A cached file, read with `weights_only=True`; a damaged one is an error saying what to do."""
    try:
        saved = torch.load(path, weights_only=True)
        if not isinstance(saved, dict):
            raise ValueError(f"it holds a {type(saved).__name__}, not a dict")
        return saved
    except Exception as error:  # truncated, overwritten, not a torch file at all
        raise DamagedCacheError(
            f"The cached oracle {path} is damaged ({type(error).__name__}: {str(error)[:120]}). Delete that "
            "file and run the command again: the oracle is trained anew (the dataset preset says how long)."
        ) from None
