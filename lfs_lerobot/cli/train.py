"""`lerobot train policy=<preset> dataset=<preset> [key=value ...] [--lerobot.flag=value ...]`."""

from __future__ import annotations

import math
import os
from pathlib import Path

from lfs_lerobot.cli.args import Command, as_int, flag_value
from lfs_lerobot.cli.lerobot_script import run_script
from lfs_lerobot.cli.resolve import DatasetRef, resolve_dataset
from lfs_lerobot.presets import PresetError, load_preset

COMMAND = Command(
    name="train",
    summary="Train a policy preset on a dataset preset with `lerobot-train`, evaluating it in the "
    "simulator the dataset was recorded in.",
    keys={
        "policy": "policy preset",
        "dataset": "dataset preset",
        "root": "dataset folder (default: $HF_LEROBOT_HOME/lfs/<dataset>[-overrides])",
        "image_size": "select the dataset collected at this frame size",
        "episode_length": "select the dataset collected with this episode length",
        "output_dir": "run folder (default: runs/<policy>-<dataset>-seed<seed>)",
        "seed": "training seed (default 1000, LeRobot's)",
        "steps": "optimizer steps (default: from the preset's epochs)",
        "epochs": "passes over the dataset, converted to steps (default: the preset's)",
        "batch_size": "batch size (default: the preset's)",
        "num_workers": "data loader workers (default: the preset's)",
        "lr": "learning rate (default: the preset's)",
        "camera": "camera to train on (default: the dataset's first)",
        "device": "cpu, cuda or mps (default: LeRobot's choice)",
        "eval_episodes": "evaluation episodes at the end (default: the dataset preset's)",
    },
    required=("policy", "dataset"),
    passthrough="lerobot-train",
)

# key=value -> --policy.<field>
POLICY_KEYS = {"lr": "lr", "camera": "image_key", "device": "device"}


def env_flags(dataset: DatasetRef) -> list[str]:
    """The evaluation env, rebuilt from the settings the dataset recorded."""
    return [f"--env.{key}={flag_value(value)}" for key, value in dataset.metadata["env"].items()]


def eval_flags(dataset: DatasetRef, episodes: int) -> list[str]:
    return [f"--eval.n_episodes={episodes}", f"--eval.batch_size={min(episodes, os.cpu_count() or 1)}"]


def default_eval_episodes(dataset: DatasetRef) -> int:
    return load_preset("dataset", dataset.name).get("eval", {}).get("episodes", 10)


def lerobot_train_args(values: dict[str, str]) -> list[str]:
    preset = load_preset("policy", values["policy"])
    dataset = resolve_dataset(values)
    train = {**preset.get("train", {})}
    for key in ("batch_size", "num_workers", "epochs"):
        train[key] = as_int(values, key, train.get(key))
    frames = sum(e["length"] for e in dataset.metadata["episodes"])
    steps = as_int(values, "steps") or math.ceil(train.pop("epochs") * frames / train["batch_size"])
    train.pop("epochs", None)
    seed = as_int(values, "seed", 1000)
    output_dir = Path(values.get("output_dir", f"runs/{values['policy']}-{dataset.name}-seed{seed}"))
    if output_dir.exists():
        raise PresetError(f"output_dir {output_dir} already exists; pass output_dir=<new folder> "
                          "(or --resume=true to continue that run).")
    policy = dict(preset["policy"])
    args = [f"--policy.type={policy.pop('type')}"]
    args += [f"--policy.{k}={flag_value(v)}" for k, v in policy.items()]
    args += [f"--policy.{POLICY_KEYS[k]}={values[k]}" for k in POLICY_KEYS if k in values]
    args += ["--policy.push_to_hub=false", f"--dataset.repo_id={dataset.repo_id}",
             f"--dataset.root={dataset.root}"]
    args += env_flags(dataset)
    args += eval_flags(dataset, as_int(values, "eval_episodes", default_eval_episodes(dataset)))
    args += [f"--{k}={flag_value(v)}" for k, v in train.items()]
    log_freq = max(1, min(200, steps // 10))
    args += [f"--steps={steps}", f"--seed={seed}", f"--output_dir={output_dir}", f"--env_eval_freq={steps}",
             f"--save_freq={steps}", f"--log_freq={log_freq}", "--wandb.enable=false"]
    return args


def run(values: dict[str, str], passthrough: list[str]) -> int:
    return run_script("lerobot-train", lerobot_train_args(values) + passthrough)
