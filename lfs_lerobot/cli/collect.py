"""`lerobot collect dataset=<preset> episodes=N [workers=W] [root=DIR] [push=true [repo_id=<owner/name>]]`."""

from __future__ import annotations

from pathlib import Path

from lfs_lerobot import hub
from lfs_lerobot.cli.args import WRITABLE_FOLDER, Command, as_bool, as_float, as_int
from lfs_lerobot.cli.args import preset as preset_value
from lfs_lerobot.cli.resolve import dataset_repo_id, default_root, env_settings
from lfs_lerobot.presets import PresetError, load_preset

COMMAND = Command(
    name="collect",
    summary="Roll out a dataset preset's privileged oracle and write a LeRobot v3.0 dataset "
    "(resumable: run the same command again after an interruption).",
    keys={
        "dataset": "dataset preset",
        "episodes": "number of episodes (default: the preset's)",
        "workers": "parallel worker processes (default: one per core, or 1 for a job too small to gain)",
        "root": "dataset folder (default: $HF_LEROBOT_HOME/lfs/<preset>[-overrides])",
        "seed": "seed of episode 0; episode i uses seed + i (default: the preset's)",
        "image_size": "square frame side in pixels (default: the preset's)",
        "episode_length": "policy steps per episode (default: the preset's)",
        "render_quality": "default (the simulators' own rendering) or fast (no shadows, reflections or "
                          "multisampling: for CPU-sized datasets); evaluation renders the same way",
        "keep_only_successful": "true/false: retry seeds until the oracle succeeds",
        "action_noise": "std of noise added to executed actions, labels stay the oracle's (DART)",
        "oracle_path": "the oracle's expert file, for a machine that cannot download it (dapg: "
                       "hand_dapg's <task>-v0.pickle; checked against its pinned sha256)",
        "push": "true: push the dataset to the Hub when it is complete, with LeRobot's "
                "LeRobotDataset.push_to_hub (needs repo_id= or $HF_USER; docs/hub.md)",
        "repo_id": "the dataset's Hub id (default: $HF_USER/<folder name>, or local/<folder name>)",
    },
    required=("dataset",),
    values={"root": WRITABLE_FOLDER, "dataset": preset_value("dataset")},  # made there, from a preset
)



def run(values: dict[str, str], passthrough: list[str]) -> int:
    from lfs_lerobot.collect import CollectionPlan, collect  # deferred: simulators and torch, not for --help

    name = values["dataset"]
    preset = load_preset("dataset", name)
    if "oracle" not in preset:
        record = preset.get("record", {})
        task = preset.get("env", {}).get("task", "reach")
        raise PresetError(
            f"Dataset preset '{name}' has no oracle: it is recorded by teleoperation. Record it with "
            f"`lerobot record robot={record.get('robot', 'xarm7_sim')} task={task} "
            f"teleop={record.get('teleop', 'scripted')} episodes={record.get('episodes', 10)}` "
            "(robot=xarm7 with teleop=keyboard_ee, gamepad or spacemouse on the real arm).")
    options = preset.get("collect", {})
    push = as_bool(values, "push", False)
    repo_id = dataset_repo_id(name, values, push)
    if push:
        hub.check_can_push(repo_id)
    episodes = as_int(values, "episodes", options.get("episodes", 100))
    if episodes < 1:
        raise PresetError(f"episodes={episodes}: need at least 1 episode.")
    oracle = dict(preset["oracle"])
    if "oracle_path" in values:
        if oracle.get("kind") != "dapg":
            raise PresetError(f"oracle_path= applies to the dapg oracle (the adroit_* presets); "
                              f"preset '{name}' uses {oracle.get('kind')}, which needs no file.")
        oracle["path"] = str(Path(values["oracle_path"]).expanduser().resolve())
    plan = CollectionPlan(
        preset=name,
        env=env_settings(name, values),
        oracle=oracle,
        episodes=episodes,
        seed=as_int(values, "seed", options.get("seed", 0)),
        keep_only_successful=as_bool(values, "keep_only_successful",
                                     options.get("keep_only_successful", False)),
        action_noise=as_float(values, "action_noise", options.get("action_noise", 0.0)),
        root=Path(values["root"]) if "root" in values else default_root(name, values),
        workers=as_int(values, "workers"),  # None: one per core, or 1 for a small job (collect_workers)
        repo_id=repo_id,
    )
    root = collect(plan)
    if push:
        hub.push_dataset(repo_id, root)
    return 0
