"""The `encoder=` string: which pre-trained representation a policy uses and where it comes from.

    pvr | pvr_fused | mvp | r3m     the built-in encoders (published-format loaders: pretrained.py)
    timm:<model name>               a timm model (`timm.create_model(name, num_classes=0)`)
    hf:<repo id or local folder>    a transformers vision model (`AutoModel`; the `hf` extra)
    <module>:<factory>              a researcher's own code: `factory()` in an importable module, or
    <path/to/file.py>:<factory>     in a Python file (the contract: docs/benchmark_your_representation.md)

Parsing is cheap (no torch, timm or transformers import): configs validate their `encoder` with it.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lfs_lerobot.presets import UserError

BUILTIN_NAMES = ("pvr", "pvr_fused", "mvp", "r3m")
SOURCES = ("builtin", "timm", "hf", "module")
# hf: which output is the feature: the model's pooled output, the first (CLS) token of the last hidden
# state, or the mean of all its tokens.
FEATURES = ("pooler_output", "cls", "mean")
FORMS = ("pvr, pvr_fused, mvp, r3m, timm:<model name>, hf:<repo id or folder>, <module>:<factory> or "
         "<file.py>:<factory>")
_IDENTIFIER = r"[A-Za-z_]\w*"
RECORD_FILE = "encoder.json"  # a checkpoint's encoder record, beside its config.json (registry.py)


class EncoderError(UserError, ValueError):
    """An encoder that cannot be built as named (unknown model, wrong contract, missing extra): one line."""


@dataclass(frozen=True)
class EncoderRef:
    spec: str  # as written: "timm:resnet18"
    source: str  # one of SOURCES
    name: str  # "resnet18", the repo id or folder, "pkg.mod:make", or the built-in name

    @property
    def label(self) -> str:
        """A folder-safe form of the spec (run folders, default output_dir)."""
        return re.sub(r"[^\w.-]+", "_", self.spec).strip("_")


@dataclass(frozen=True)
class Preprocessing:
    """What the encoder's input must be: frames in [0, 1] -> resize the short side to `resize_size` ->
    center crop `input_size` -> (x - mean) / std."""

    input_size: int
    resize_size: int
    mean: tuple[float, float, float]
    std: tuple[float, float, float]
    interpolation: str = "bilinear"  # bilinear or bicubic (antialiased), as torch's F.interpolate


@dataclass
class Built:
    """What a source's builder returns: the network on preprocessed images, its preprocessing, its
    declared feature size (None: measured) and what the record says about it (license, versions...)."""

    module: Any  # nn.Module: (N, 3, input_size, input_size) normalized -> (N, feature_dim)
    preprocessing: Preprocessing
    feature_dim: int | None
    info: dict[str, Any] = field(default_factory=dict)


def parse_encoder(spec: str) -> EncoderRef:
    """The encoder string's source and name; EncoderError on a malformed one."""
    text = spec.strip() if isinstance(spec, str) else ""
    if text in BUILTIN_NAMES:
        return EncoderRef(text, "builtin", text)
    source, sep, name = text.partition(":")
    if sep and source in ("timm", "hf"):
        if not name:
            raise EncoderError(f"encoder {spec!r} names no model after '{source}:'.")
        return EncoderRef(text, source, name)
    module, sep, factory = text.rpartition(":")
    if sep and module and re.fullmatch(_IDENTIFIER, factory) and (
            module.endswith(".py") or re.fullmatch(rf"{_IDENTIFIER}(\.{_IDENTIFIER})*", module)):
        return EncoderRef(text, "module", text)
    raise EncoderError(f"Unknown encoder {spec!r}: expected {FORMS}.")


def absolute(spec: str) -> str:
    """The spec with a local hf folder or a factory's .py file as an absolute path, so that every process
    of a run (lerobot-train, lerobot-eval, in other folders) finds the same encoder."""
    ref = parse_encoder(spec)
    if ref.source == "hf" and Path(ref.name).expanduser().is_dir():
        return f"hf:{Path(ref.name).expanduser().resolve()}"
    if ref.source == "module":
        module, _, factory = ref.name.rpartition(":")
        if module.endswith(".py"):
            return f"{Path(module).expanduser().resolve()}:{factory}"
    return ref.spec


def read_record(model_dir: str | Path) -> dict[str, Any] | None:
    """A checkpoint's encoder record (encoder.json), if it has one (older checkpoints and LfS do not)."""
    path = Path(model_dir) / RECORD_FILE
    return json.loads(path.read_text()) if path.is_file() else None
