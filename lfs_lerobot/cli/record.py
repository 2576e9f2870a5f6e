"""`lerobot record robot=<preset> task=reach|pick teleop=<name> episodes=N [root=DIR] [push=false]`.

Wraps `lerobot-record` for the xArm and its twin: the dataset goes to `$HF_LEROBOT_HOME/lfs/xarm_<task>`
(the `xarm_<task>` dataset preset's folder) unless `root=`. `episodes=` is the total wanted: when the
folder already holds episodes (an interrupted or earlier recording) the same command resumes with
`--resume=true` and records only the rest, so no saved episode is lost. Afterwards
`meta/lfs_lerobot.json` records what `lerobot train` needs.

Nothing is pushed to the Hub unless `push=true`: then, once `meta/lfs_lerobot.json` is written, the
dataset goes to `repo_id=` (default `$HF_USER/xarm_<task>`) with LeRobot's `LeRobotDataset.push_to_hub`,
the call lerobot-record's own `--dataset.push_to_hub=true` makes; lerobot-record would push before that
file exists, so it always gets `--dataset.push_to_hub=false` (docs/hub.md).
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from lfs_lerobot import dataset_meta, hub
from lfs_lerobot.cli.args import WRITABLE_FOLDER, Command, as_bool, as_int, one_of
from lfs_lerobot.cli.resolve import dataset_repo_id, default_root, env_settings
from lfs_lerobot.dataset_meta import recorded_episodes
from lfs_lerobot.lerobot_scripts import run_script
from lfs_lerobot.optional import require_all, robot_packages, teleop_packages
from lfs_lerobot.presets import PresetError, load_preset
from lfs_lerobot.robot.features import TASK_DESCRIPTIONS
from lfs_lerobot.robot.robot_preset import robot_fields, robot_flags

TELEOPS = ("keyboard_ee", "gamepad", "spacemouse", "scripted")

COMMAND = Command(
    name="record",
    summary="Record teleoperated xArm episodes (the arm, robot=xarm7, or its twin, robot=xarm7_sim) into a "
    "LeRobot dataset with `lerobot-record`; run the same command again to resume an interrupted recording.",
    keys={
        "robot": "robot preset (default: the dataset preset's, xarm7_sim)",
        "task": "reach or pick",
        "teleop": f"{', '.join(TELEOPS)} (default: scripted on the twin, keyboard_ee on the arm)",
        "episodes": "total episodes wanted in the dataset (default: the dataset preset's, 10 / 20)",
        "root": "dataset folder (default: $HF_LEROBOT_HOME/lfs/xarm_<task>[-overrides])",
        "push": "true: push the dataset to the Hub when done, with LeRobot's LeRobotDataset.push_to_hub "
                "(needs repo_id= or $HF_USER; docs/hub.md)",
        "repo_id": "the dataset's Hub id (default: $HF_USER/xarm_<task>[-overrides], or local/...)",
        "image_size": "square frame side in pixels (default: the preset's)",
        "episode_length": "commands per episode (default: the preset's, 50)",
        "reset_time_s": "seconds between episodes to reset the scene (default: the robot preset's)",
    },
    required=("task",),
    passthrough="lerobot-record",
    values={"teleop": one_of(*TELEOPS), "root": WRITABLE_FOLDER},  # the dataset is recorded there
)


class RecordPlan:
    def __init__(self, values: dict[str, str]):
        task = values["task"]
        self.dataset = f"xarm_{task}"
        try:
            preset = load_preset("dataset", self.dataset)
        except PresetError:
            raise PresetError(f"task={task}: valid tasks are reach, pick.") from None
        options = preset.get("record", {})
        self.robot = values.get("robot", options.get("robot", "xarm7_sim"))
        self.env = env_settings(self.dataset, values)
        overrides: dict[str, Any] = {"image_size": self.env["image_size"]}
        self.fields = robot_fields(self.robot, task)
        self.twin = self.fields["type"] == "xarm_sim"
        if self.twin:
            overrides["episode_length"] = self.env["episode_length"]
        self.fields.update(overrides)
        self.teleop = values.get("teleop", options.get("teleop", "scripted") if self.twin else "keyboard_ee")
        if self.teleop not in TELEOPS:
            raise PresetError(f"teleop={self.teleop}: valid teleoperators are {', '.join(TELEOPS)}.")
        if self.teleop == "scripted" and not self.twin:
            raise PresetError(
                "teleop=scripted reads the twin's privileged state; on the real arm use "
                "keyboard_ee, gamepad or spacemouse."
            )
        require_all(robot_packages(self.fields) + teleop_packages(self.teleop))  # before lerobot-record
        self.task = task
        self.episodes = as_int(values, "episodes", options.get("episodes", 10))
        if self.episodes < 1:
            raise PresetError(f"episodes={self.episodes}: need at least 1 episode.")
        self.root = Path(values["root"]) if "root" in values else default_root(self.dataset, values)
        self.push = as_bool(values, "push", False)
        self.repo_id = dataset_repo_id(self.dataset, values, self.push)
        robot_preset = load_preset("robot", self.robot)
        self.reset_time_s = float(
            values.get("reset_time_s", robot_preset.get("record", {}).get("reset_time_s", 0))
        )
        self.existing = recorded_episodes(self.root)
        if self.root.exists() and self.existing is None:
            raise PresetError(
                f"{self.root} exists but is not a LeRobot dataset; pass root=<another folder> or delete it."
            )

    def lerobot_record_args(self) -> list[str]:
        fields = dict(self.fields)
        resume = bool(self.existing)
        if self.twin:  # new scenes on resume, not the saved episodes' scenes again
            fields["seed"] = int(fields.get("seed", 0)) + (self.existing or 0)
        fps = int(fields.get("fps", 10))
        args = robot_flags(fields) + [f"--teleop.type={self.teleop}"]
        if self.teleop == "scripted":
            args.append(f"--teleop.seed={self.existing or 0}")
        args += [
            f"--dataset.repo_id={self.repo_id}",
            f"--dataset.root={self.root}",
            f"--dataset.single_task={TASK_DESCRIPTIONS[self.task]}",
            f"--dataset.fps={fps}",
            f"--dataset.episode_time_s={self.env['episode_length'] / fps:g}",
            f"--dataset.reset_time_s={self.reset_time_s:g}",
            f"--dataset.num_episodes={self.episodes - (self.existing or 0)}",
            "--dataset.push_to_hub=false",  # pushed after meta/lfs_lerobot.json is written (run)
            "--dataset.no_stamp=true",
            "--play_sounds=false",
            "--display_data=false",
        ]
        return args + (["--resume=true"] if resume else [])

    def env_record(self) -> dict[str, Any] | None:
        """The evaluation env for `lerobot train` / `lerobot eval`: the twin, when the data came from it."""
        return {**self.env, "robot": self.robot} if self.twin else None


def write_metadata(plan: RecordPlan) -> dict[str, Any]:
    from lerobot.datasets import LeRobotDatasetMetadata  # deferred: heavy (a second), after recording only

    meta = LeRobotDatasetMetadata(plan.repo_id, root=plan.root)
    lengths = [int(n) for n in meta.episodes["length"]]
    metadata = {
        "preset": plan.dataset,
        "task": plan.task,
        "env": plan.env_record(),
        "robot": plan.robot,
        "robot_type": meta.robot_type,
        "teleop": plan.teleop,
        "recorded_with": "lerobot-record",
        "fps": meta.fps,
        "episodes": [{"episode": i, "length": n} for i, n in enumerate(lengths)],
        "settings": {"robot": plan.fields, "teleop": plan.teleop},
    }
    dataset_meta.write_metadata(plan.root, metadata)
    return metadata


def run(values: dict[str, str], passthrough: list[str]) -> int:
    plan = RecordPlan(values)
    if plan.push:
        hub.check_can_push(plan.repo_id)
    if plan.existing == 0:  # created, then stopped before the first episode was saved: nothing to keep
        shutil.rmtree(plan.root)
        plan.existing = None
    if plan.existing and plan.existing >= plan.episodes:
        print(
            f"{plan.root} already holds {plan.existing} episodes (episodes={plan.episodes}); "
            "nothing to record."
        )
    else:
        if plan.existing:
            print(
                f"Resuming: {plan.root} holds {plan.existing} episodes; recording "
                f"{plan.episodes - plan.existing} more."
            )
        code = run_script("lerobot-record", plan.lerobot_record_args() + passthrough)
        if recorded_episodes(plan.root) in (None, 0):
            return code or 1
        if code != 0:
            print(
                f"lerobot-record stopped (exit code {code}); the saved episodes are kept: run the same "
                "command again to record the rest."
            )
            write_metadata(plan)
            return code
    metadata = write_metadata(plan)
    print(
        f"\nDataset at {plan.root}: {len(metadata['episodes'])} episodes. Train on it with:\n  lerobot train "
        f"policy=lfs_aug dataset={plan.dataset}" + (f" root={plan.root}" if "root" in values else "")
    )
    if plan.push:
        hub.push_dataset(plan.repo_id, plan.root)
    return 0
