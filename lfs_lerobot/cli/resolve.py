"""Where a dataset preset's data lives, and the env settings it was recorded with."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lfs_lerobot import hub
from lfs_lerobot.cli.args import unwritable
from lfs_lerobot.dataset_meta import METADATA_FILE, read_metadata
from lfs_lerobot.envs.render_quality import RENDER_QUALITIES
from lfs_lerobot.paths import dataset_dir
from lfs_lerobot.presets import PresetError, load_preset

# Overrides that change the recorded observations, so they get their own dataset folder.
ENV_OVERRIDES = ("image_size", "episode_length", "render_quality")
INT_OVERRIDES = ("image_size", "episode_length")
DMC_CONTROL_STEPS = 1000  # dm_control's time limit, in control steps, for every suite task used here


def env_settings(name: str, values: dict[str, str]) -> dict[str, Any]:
    """The preset's env settings with `image_size=` / `episode_length=` / `render_quality=` applied."""
    env = load_preset("dataset", name)["env"]
    for key in ENV_OVERRIDES:
        if key in values:
            try:
                env[key] = int(values[key]) if key in INT_OVERRIDES else values[key]
            except ValueError:
                raise PresetError(f"{key}={values[key]} is not an integer.") from None
    if env.get("render_quality", "default") not in RENDER_QUALITIES:
        raise PresetError(f"render_quality={env['render_quality']}: valid settings are "
                          f"{', '.join(RENDER_QUALITIES)}.")
    if env.get("type") == "lfs_dmc":  # dm_control ends every episode after 1000 control steps
        longest = DMC_CONTROL_STEPS // int(env.get("action_repeat", 1))
        if int(env["episode_length"]) > longest:
            raise PresetError(f"episode_length={env['episode_length']}: DMControl episodes end after "
                              f"{DMC_CONTROL_STEPS} control steps, so with action_repeat "
                              f"{env.get('action_repeat', 1)} at most {longest} policy steps.")
    return env


def default_root(name: str, values: dict[str, str]) -> Path:
    base = load_preset("dataset", name)["env"]
    env = env_settings(name, values)
    unset = {"render_quality": "default"}  # a preset without the key renders at the default
    changed = [key for key in ENV_OVERRIDES if env.get(key, unset.get(key)) != base.get(key, unset.get(key))]
    suffix = "".join(f"-{key}{env[key]}" if key in INT_OVERRIDES else f"-{env[key]}" for key in changed)
    return dataset_dir(f"{name}{suffix}")


def dataset_repo_id(name: str, values: dict[str, str], push: bool = False) -> str:
    """The repo id `lerobot collect` / `lerobot record` give a preset's dataset: `repo_id=`, else
    `<$HF_USER or local>/<its folder's name>` (hub.repo_id); the folder stays
    `$HF_LEROBOT_HOME/lfs/<preset>[-overrides]` unless `root=`."""
    return hub.repo_id(values, default_root(name, values).name, push)


@dataclass
class DatasetRef:
    name: str  # the dataset preset it was made with
    root: Path
    metadata: dict[str, Any]
    repo_id: str  # the Hub id given, or dataset_repo_id's
    from_hub: bool = False  # given as dataset=<owner/name>

    @property
    def label(self) -> str:
        """Its part of a run folder's name: the preset, or the Hub dataset's name."""
        return self.repo_id.split("/")[1] if self.from_hub else self.name


def collect_command(name: str, values: dict[str, str]) -> str:
    extra = "".join(f" {k}={values[k]}" for k in (*ENV_OVERRIDES, "root") if k in values)
    preset = load_preset("dataset", name)
    if "record" in preset:  # teleoperated (the xArm): recorded, not collected
        record = preset["record"]
        return (f"lerobot record robot={record.get('robot', 'xarm7_sim')} task={preset['env']['task']} "
                f"teleop={record.get('teleop', 'scripted')} episodes={record.get('episodes', 10)}{extra}")
    return f"lerobot collect dataset={name}{extra}"


def resolve_hub_dataset(values: dict[str, str], ours: bool = True) -> DatasetRef:
    """`dataset=<owner/name>`: LeRobot's local copy, or the Hub's in LeRobot's cache (hub.dataset_root);
    `root=`: that folder instead. `ours`: it must be one `lerobot collect` or `lerobot record` made
    (meta/lfs_lerobot.json says which preset and env), as training and evaluation need."""
    name = values["dataset"]
    for key in ENV_OVERRIDES:
        if key in values:
            raise PresetError(f"{key}= selects a preset's dataset folder; dataset={name} is one dataset "
                              f"already: leave {key}= out.")
    root = Path(values["root"]).expanduser() if "root" in values else hub.dataset_root(name)
    if "root" in values and not (root / "meta" / "info.json").is_file():
        raise PresetError(f"root={values['root']}: no LeRobot dataset there (no meta/info.json); leave root= "
                          f"out to use LeRobot's copy of {name}.")
    metadata = read_metadata(root)
    if metadata is None and ours:
        raise PresetError(f"dataset={name}: not a dataset made by `lerobot collect` or `lerobot record` (no "
                          f"{METADATA_FILE} in {root}), so there is no env to evaluate in; `lerobot viz "
                          f"dataset={name}` shows any LeRobot dataset.")
    metadata = metadata or {}
    preset = metadata.get("preset") or name.split("/")[1]
    return DatasetRef(preset, root, metadata, repo_id=name, from_hub=True)


def dataset_preset(values: dict[str, str]) -> str:
    """The dataset preset of `dataset=`: itself, or the one a Hub dataset was made with."""
    name = values["dataset"]
    return resolve_hub_dataset(values).name if hub.is_repo_id(name) else name


def resolve_dataset(values: dict[str, str], ours: bool = True) -> DatasetRef:
    """An existing, complete dataset for `dataset=` (+ `root=`, `image_size=`, `episode_length=`); a Hub
    dataset id `owner/name` resolves as LeRobot resolves it (resolve_hub_dataset)."""
    name = values["dataset"]
    if "/" in name and hub.is_repo_id(name):
        return resolve_hub_dataset(values, ours)
    load_preset("dataset", name)  # unknown presets fail here, listing the valid ones
    root = Path(values["root"]) if "root" in values else default_root(name, values)
    metadata = read_metadata(root)
    problem = unwritable(root) if metadata is None and "root" in values and not root.exists() else None
    if problem:  # collecting there would fail too
        raise PresetError(f"root={values['root']}: no dataset there, and {problem}; pass root=<the dataset's "
                          "folder>.")
    if metadata is None:
        where = f"root={values['root']}: not a dataset of preset '{name}'" if "root" in values else \
            f"No dataset for preset '{name}' at {root}"
        raise PresetError(
            f"{where} (no {METADATA_FILE}). Make it with: `{collect_command(name, values)}`."
        )
    return DatasetRef(name, root, metadata, hub.repo_id({}, default_root(name, values).name, push=False))
