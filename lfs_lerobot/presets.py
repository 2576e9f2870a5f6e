"""Preset files: plain YAML data in `datasets_cfg/`, `policies/`, `robot_cfg/` and `studies/`.

In a source checkout they are read from the repository's top-level folders; an installed wheel
carries the same files as `lfs_lerobot/_presets/<folder>/`.
"""

from __future__ import annotations

import difflib
from functools import cache
from pathlib import Path
from typing import Any

import yaml

PRESET_KINDS = {"dataset": "datasets_cfg", "policy": "policies", "robot": "robot_cfg", "study": "studies"}

_PACKAGE_DIR = Path(__file__).resolve().parent
MAX_LISTED = 12  # an unknown name's message lists every preset up to this many


class UserError(Exception):
    """Something the user can fix (a value, a file, a package); the message says how. The `lerobot`
    command prints it alone, with no traceback, and exits with code 2."""


class PresetError(UserError, ValueError):
    """A preset name, key or value that the user got wrong; the message says how to fix it."""


class MissingPackageError(UserError, ImportError):
    """An optional package (camera, teleoperator or robot SDK) is not installed; the message says how."""


def preset_dir(kind: str) -> Path:
    folder = PRESET_KINDS[kind]
    installed = _PACKAGE_DIR / "_presets" / folder
    return installed if installed.is_dir() else _PACKAGE_DIR.parent / folder


def preset_names(kind: str) -> list[str]:
    return sorted(p.stem for p in preset_dir(kind).glob("*.yaml"))


def _load(kind: str, name: str) -> dict[str, Any]:
    path = preset_dir(kind) / f"{name}.yaml"
    if not path.is_file():
        names = preset_names(kind)
        if len(names) <= MAX_LISTED:
            valid = f"Valid {kind} presets: {', '.join(names) or '(none)'}."
        else:  # a line stays short: the closest names, and where the rest are
            close = difflib.get_close_matches(name, names, n=4, cutoff=0.3)
            valid = (f"Closest: {', '.join(close)}; " if close else "") + \
                f"{len(names)} {kind} presets in all."
        raise PresetError(f"Unknown {kind} preset '{name}'. {valid} Presets are the YAML files in "
                          f"{preset_dir(kind)}.")
    return _read(path)


@cache
def _read(path: Path) -> dict[str, Any]:
    """A preset file, read once per process (keyed by its path: two folders of presets never mix)."""
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict):
        raise PresetError(f"Preset file {path} must hold a YAML mapping, found {type(data).__name__}.")
    return data


def load_preset(kind: str, name: str) -> dict[str, Any]:
    """The preset as a fresh nested dict (callers may modify it)."""
    return yaml.safe_load(yaml.safe_dump(_load(kind, name)))


DEFAULT_PRECISION = "fp32"  # a run's precision where no preset or key names one


def precision_of(study: dict[str, Any]) -> str:
    """The precision a study's runs train in: its `train: precision`, else the default."""
    return str(study.get("train", {}).get("precision", DEFAULT_PRECISION))
