"""Published encoder checkpoints: safe reading, download with a sha256 check, strict loading with an error
that names the expected format (never a silent random init), and content hashes."""

from __future__ import annotations

import argparse
import hashlib
import logging
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
from torch import nn

from lfs_lerobot.hashing import sha256_file

# MAE-style files may keep their training arguments (an argparse.Namespace of plain values).
SAFE_GLOBALS: list[Any] = [argparse.Namespace]


class WeightFormatError(ValueError):
    """A checkpoint that is not in the format its encoder was published in."""


def state_sha256(module: nn.Module) -> str:
    """Hash of a module's parameters and buffers (names, dtypes, shapes, bytes): its weights' identity."""
    digest = hashlib.sha256()
    for key, tensor in sorted(module.state_dict().items()):
        t = tensor.detach().cpu().contiguous()
        digest.update(f"{key}:{t.dtype}:{tuple(t.shape)}".encode())
        digest.update(t.view(-1).view(torch.uint8).numpy().tobytes())
    return digest.hexdigest()


def read_checkpoint(path: Path) -> Any:
    """A .safetensors file, or torch.load with the weights-only unpickler (plus SAFE_GLOBALS): a file
    cannot run code."""
    if Path(path).suffix == ".safetensors":
        from safetensors.torch import load_file

        try:
            return load_file(path)
        except Exception as error:
            raise WeightFormatError(f"{path}: not a readable safetensors file ({error}).") from error
    try:
        with torch.serialization.safe_globals(SAFE_GLOBALS):
            return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as error:
        reason = str(error).strip().splitlines()[0]
        raise WeightFormatError(f"{path}: the weights-only loader refused this file ({reason}). Only "
                                "tensors, containers and plain values are loaded; re-save the state dict "
                                "alone.") from error


# Where training scripts nest the weights (timm's own loader looks in the same places).
NESTING_KEYS = ("state_dict_ema", "model_ema", "state_dict", "model", "module")


def plain_state_dict(checkpoint: Any) -> dict[str, torch.Tensor]:
    """The state dict in a checkpoint: a dict of tensors as saved by `torch.save(model.state_dict())` or
    safetensors, or one nested under a training script's key; `module.` (DataParallel) prefixes dropped."""
    state = checkpoint
    while isinstance(state, dict) and not any(isinstance(v, torch.Tensor) for v in state.values()):
        state = next((state[k] for k in NESTING_KEYS if isinstance(state.get(k), dict)), None)
    if not isinstance(state, dict):
        return {}
    return {k.removeprefix("module."): v for k, v in state.items() if isinstance(v, torch.Tensor)}


def download(url: str, dest: Path, sha256: str | None) -> Path:
    """`url` -> `dest` (kept as a cache), verified against `sha256` when the publisher's hash is known."""
    if dest.is_file() and (sha256 is None or sha256_file(dest) == sha256):
        return dest
    dest.parent.mkdir(parents=True, exist_ok=True)
    part = dest.with_name(dest.name + ".part")
    logging.info("Downloading %s -> %s", url, dest)
    try:
        torch.hub.download_url_to_file(url, str(part), progress=True)
    except Exception as error:
        raise FileNotFoundError(f"Could not download {url} ({error}). Download it by hand and pass its path "
                                "with encoder_weights=PATH.") from error
    if sha256 is not None and (found := sha256_file(part)) != sha256:
        part.unlink()
        raise WeightFormatError(f"{url}: sha256 {found} does not match the published {sha256}; file removed.")
    part.replace(dest)
    return dest


def describe(checkpoint: Any) -> str:
    if not isinstance(checkpoint, dict):
        return f"a {type(checkpoint).__name__}"
    keys = list(checkpoint)
    nested = next((v for v in checkpoint.values() if isinstance(v, dict) and v), None)
    inner = f"; first nested keys {list(nested)[:3]}" if nested else ""
    return f"top-level keys {keys[:6]}{inner}"


def load_weights(module: nn.Module, path: Path, extract: Callable[[Any], dict[str, torch.Tensor]],
                 expected: str) -> None:
    """Strictly load the state dict that `extract` takes out of the checkpoint at `path`."""
    checkpoint = read_checkpoint(path)
    try:
        state = extract(checkpoint)
    except (KeyError, TypeError, AttributeError):
        state = {}
    if not state:
        raise WeightFormatError(f"{path} is not in the expected format: {expected}. "
                                f"Found {describe(checkpoint)}.")
    try:
        module.load_state_dict(state, strict=True)
    except RuntimeError as error:
        detail = str(error).strip().splitlines()
        raise WeightFormatError(f"{path} does not match the expected format: {expected}. "
                                f"{' '.join(detail[:3])[:600]}") from error
