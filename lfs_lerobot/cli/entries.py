"""The entries of a study's `policies:` list: a policy preset (`lfs_aug`), or an encoder (`timm:resnet18`:
the `frozen` policy on it, lfs_lerobot/encoders/spec.py), each optionally followed by `lerobot train`
keys for that entry alone:

    policies: [lfs_aug, timm:resnet18, "timm:resnet18 random_weights=true",
               "frozen_ft_aug encoder=hf:facebook/dinov2-small"]

The entry, as written, labels its rows; its run folders take a folder-safe form of it. The study's
`train:` keys apply to every entry, except the encoder keys (encoder_weights=, random_weights=,
encoder_feature=), which only the pre-trained-encoder entries take.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass

from lfs_lerobot.cli import train
from lfs_lerobot.encoders.spec import parse_encoder
from lfs_lerobot.presets import PresetError, load_preset

# Keys a study sets for every run itself.
STUDY_OWNED = ("policy", "dataset", "root", "output_dir", "seed", "protocol", "resume", "explain",
               "image_size", "episode_length", "render_quality")


@dataclass(frozen=True)
class Entry:
    text: str  # as written in the preset: the row label
    keys: dict[str, str]  # lerobot train keys: policy=, and encoder= etc.

    @property
    def folder(self) -> str:
        """The run folders' stem: the entry itself where it is folder-safe (`lfs_aug`)."""
        return re.sub(r"[^\w.-]+", "_", self.text).strip("_")

    @property
    def pretrained(self) -> bool:
        return train.is_pretrained_type(load_preset("policy", self.keys["policy"])["policy"]["type"])


def parse_entry(text: str) -> Entry:
    """An entry's policy preset and keys; PresetError naming the entry when one is wrong."""
    try:
        tokens = shlex.split(str(text))
    except ValueError as error:
        raise PresetError(f"policies entry {text!r}: {error}.") from None
    if not tokens:
        raise PresetError("policies: an empty entry.")
    head, rest = tokens[0], tokens[1:]
    keys = {"policy": "frozen", "encoder": parse_encoder(head).spec} if ":" in head else {"policy": head}
    for token in rest:
        key, sep, value = token.partition("=")
        if not sep or key not in train.COMMAND.keys or key in STUDY_OWNED:
            raise PresetError(f"policies entry {text!r}: {token!r} is not key=value of a `lerobot train` key "
                              f"the entry may set (not {', '.join(STUDY_OWNED)}).")
        keys[key] = value
    return Entry(str(text), keys)


def check_entries(study: str | None, entries: list) -> list[Entry]:
    """Every entry's preset and values (as `lerobot train` checks them), and distinct run folders; the
    errors name study preset `study` (None: the entries were given on the command line, `policies=`)."""
    where = f"Study preset '{study}': " if study else ""
    if not isinstance(entries, list) or not entries:
        raise PresetError(f"{where}policies must be a list of policy presets or encoders.")
    parsed = []
    for text in entries:
        entry = parse_entry(text)
        load_preset("policy", entry.keys["policy"])
        for key, value in entry.keys.items():
            try:
                train.COMMAND.check(key, value)
            except PresetError as error:
                raise PresetError(f"{where}policies entry {text!r}: {error}") from None
        parsed.append(entry)
    folders = [e.folder for e in parsed]
    if len(set(folders)) != len(folders):
        raise PresetError(f"{where}policies {entries} give the same run folder twice.")
    return parsed


def entry_args(text: str, train_keys: dict[str, str]) -> dict[str, str]:
    """The `lerobot train` keys of the entry's runs: the study's, then the entry's own."""
    entry = parse_entry(text)
    shared = train_keys if entry.pretrained else {k: v for k, v in train_keys.items()
                                                   if k not in train.ENCODER_KEYS}
    return {**shared, **entry.keys}


def folder_of(text: str) -> str:
    return parse_entry(text).folder
