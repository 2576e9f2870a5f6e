"""`lerobot train policy=<preset> dataset=<preset> [key=value ...] [--lerobot.flag=value ...]`."""

from __future__ import annotations

import math
import os
import shlex
from pathlib import Path

from lfs_lerobot.cli.args import Command, as_bool, as_int, flag_value
from lfs_lerobot.cli.resolve import DatasetRef, resolve_dataset
from lfs_lerobot.lerobot_scripts import run_script
from lfs_lerobot.presets import PresetError, load_preset

COMMAND = Command(
    name="train",
    summary="Train a policy preset on a dataset preset with `lerobot-train`, evaluating it in the "
    "simulator the dataset was recorded in. protocol=paper (the presets' default) evaluates every "
    "eval_every_epochs epochs with `lerobot-eval` and reports the mean of the 3 best evaluations; "
    "protocol=final evaluates the last checkpoint only, on the same fixed seeds.",
    keys={
        "policy": "policy preset",
        "dataset": "dataset preset",
        "root": "dataset folder (default: $HF_LEROBOT_HOME/lfs/<dataset>[-overrides])",
        "image_size": "select the dataset collected at this frame size",
        "episode_length": "select the dataset collected with this episode length",
        "render_quality": "select the dataset collected with this render setting (default or fast)",
        "output_dir": "run folder (default: runs/<policy>-<dataset>-seed<seed>)",
        "seed": "training seed (default 1000, LeRobot's)",
        "steps": "optimizer steps (default: from the preset's epochs)",
        "epochs": "passes over the dataset, converted to steps (default: the preset's)",
        "batch_size": "batch size (default: the preset's)",
        "num_workers": "data loader workers (default: the preset's)",
        "lr": "learning rate (default: the preset's)",
        "camera": "camera to train on (default: the dataset's first)",
        "device": "cpu, cuda or mps (default: LeRobot's choice)",
        "protocol": "paper (evaluate every eval_every_epochs, top-3 mean) or final (once, at the end)",
        "eval_every_epochs": "with protocol=paper (default: the preset's)",
        "eval_episodes": "episodes per evaluation (default: the dataset preset's)",
        "encoder_weights": "pre-trained encoders: the checkpoint in its published format (PVR fused: a "
                           "folder of its files; default: download the published file)",
        "random_weights": "pre-trained encoders: true runs with a random encoder (marked in config.json)",
        "frame_cache": "true (default): decode each video once, whole, and train on frames read from "
                       "that cache (lfs_lerobot/frame_cache.py; the same frames); false: seek in the video",
    },
    required=("policy", "dataset"),
    passthrough="lerobot-train",
)

PROTOCOLS = ("paper", "final")
# key=value -> --policy.<field>
POLICY_KEYS = {"lr": "lr", "camera": "image_key", "device": "device"}


def encoder_overrides(policy_type: str, values: dict[str, str]) -> dict[str, object]:
    """`encoder_weights=` / `random_weights=` as policy fields, for the pre-trained-encoder types only."""
    wanted = [key for key in ("encoder_weights", "random_weights") if key in values]
    if not wanted:
        return {}
    from lfs_lerobot.policies.pretrained.configuration_pretrained import ENCODER_NAMES

    if policy_type.split("_")[0] not in ENCODER_NAMES:
        raise PresetError(f"{' and '.join(wanted)} apply to pre-trained-encoder policies "
                          f"({', '.join(ENCODER_NAMES)} and their _ft / _ft_aug variants), "
                          f"not {policy_type}.")
    overrides: dict[str, object] = {}
    if "encoder_weights" in values:
        path = Path(values["encoder_weights"]).expanduser().resolve()
        if not path.exists():
            raise PresetError(f"encoder_weights={values['encoder_weights']}: no such file or folder.")
        overrides["encoder_weights"] = str(path)
    if as_bool(values, "random_weights", False):
        overrides["random_weights"] = True
    return overrides


def env_flags(dataset: DatasetRef) -> list[str]:
    """The evaluation env, rebuilt from the settings the dataset recorded (none: recorded on a real robot)."""
    return [f"--env.{key}={flag_value(value)}" for key, value in (dataset.metadata["env"] or {}).items()]


def eval_flags(episodes: int) -> list[str]:
    return [f"--eval.n_episodes={episodes}", f"--eval.batch_size={min(episodes, os.cpu_count() or 1)}"]


class TrainPlan:
    """Everything `lerobot train` resolves from presets, overrides and the dataset."""

    def __init__(self, values: dict[str, str]):
        preset = load_preset("policy", values["policy"])
        self.dataset = resolve_dataset(values)
        dataset_preset = load_preset("dataset", self.dataset.name)
        self.eval_preset = dataset_preset.get("eval", {})
        # A dataset preset may adjust the policy and training (the xArm sets: 1 frame, 1 epoch).
        self.train = {**preset.get("train", {}), **dataset_preset.get("train", {})}
        for key in ("batch_size", "num_workers", "epochs", "eval_every_epochs"):
            self.train[key] = as_int(values, key, self.train.get(key))
        self.protocol = values.get("protocol", self.train.pop("protocol", "final"))
        if self.protocol not in PROTOCOLS:
            raise PresetError(f"protocol={self.protocol}: valid protocols are {', '.join(PROTOCOLS)}.")
        self.has_env = bool(self.dataset.metadata.get("env"))  # none for data recorded on the real arm
        if not self.has_env:
            self.protocol = "final"
        frames = sum(e["length"] for e in self.dataset.metadata["episodes"])
        self.steps_per_epoch = frames / self.train["batch_size"]
        epochs, every = self.train.pop("epochs"), self.train.pop("eval_every_epochs", None) or 2
        self.steps = as_int(values, "steps") or math.ceil(epochs * self.steps_per_epoch)
        self.eval_every = self.steps
        if self.protocol == "paper" and "steps" in values:
            self.eval_every = max(1, round(every * self.steps_per_epoch))
        elif self.protocol == "paper":  # evenly spaced evaluation points, the last one at the end
            evaluations = max(1, round(epochs / every))
            self.eval_every = math.ceil(self.steps / evaluations)
            self.steps = evaluations * self.eval_every
        self.eval_episodes = as_int(values, "eval_episodes", self.eval_preset.get("episodes", 10))
        self.seed = as_int(values, "seed", 1000)
        self.seed_eval = 1000  # LeRobot's first evaluation seed: fixed, so every checkpoint sees the same
        self.policy = {**preset["policy"], **dataset_preset.get("policy", {})}
        self.policy.update(encoder_overrides(self.policy["type"], values))
        marker = "-random-weights" if self.policy.get("random_weights") else ""
        self.output_dir = Path(values.get("output_dir", f"runs/{values['policy']}{marker}-{self.dataset.name}"
                                                        f"-seed{self.seed}"))
        if self.output_dir.exists():
            raise PresetError(f"output_dir {self.output_dir} already exists; pass output_dir=<new folder> "
                              "(or --resume=true to continue that run).")
        self.frame_cache = as_bool(values, "frame_cache", True)
        self.values = values

    def lerobot_train_args(self) -> list[str]:
        policy = dict(self.policy)
        args = [f"--policy.type={policy.pop('type')}"]
        args += [f"--policy.{k}={flag_value(v)}" for k, v in policy.items()]
        args += [f"--policy.{POLICY_KEYS[k]}={self.values[k]}" for k in POLICY_KEYS if k in self.values]
        args += ["--policy.push_to_hub=false", f"--dataset.repo_id={self.dataset.repo_id}",
                 f"--dataset.root={self.dataset.root}"]
        args += env_flags(self.dataset) + (eval_flags(self.eval_episodes) if self.has_env else [])
        args += [f"--{k}={flag_value(v)}" for k, v in self.train.items()]
        # Both protocols evaluate the saved checkpoints afterwards with lerobot-eval on fixed seeds
        # (1000 + i): LeRobot's in-loop evaluation starts at the training seed, whose scenes can be
        # the demonstrations' own (collection seeds 0..N-1).
        args += [f"--steps={self.steps}", f"--seed={self.seed}", f"--output_dir={self.output_dir}",
                 "--env_eval_freq=0", f"--save_freq={self.eval_every}",
                 f"--log_freq={max(1, min(200, self.steps // 10))}", "--wandb.enable=false"]
        if self.frame_cache:  # workers read the memory-mapped cache, no video decoder: forking is safe
            args.append("--dataloader_multiprocessing_context=fork")
        return args

    def lerobot_eval_args(self) -> list[str]:
        """Fixed evaluation seeds (LeRobot's 1000 + i) at every evaluation point."""
        args = env_flags(self.dataset) + eval_flags(self.eval_episodes) + [f"--seed={self.seed_eval}"]
        return args + ([f"--policy.device={self.values['device']}"] if "device" in self.values else [])


def lerobot_train_args(values: dict[str, str]) -> list[str]:
    return TrainPlan(values).lerobot_train_args()


def run(values: dict[str, str], passthrough: list[str]) -> int:
    plan = TrainPlan(values)
    env = {"LFS_FRAME_CACHE": "1"} if plan.frame_cache else None
    code = run_script("lerobot-train", plan.lerobot_train_args() + passthrough, env)
    if code == 0 and not plan.has_env:
        task = plan.dataset.metadata.get("task", "reach")
        print(f"\nRecorded on a real robot, so no simulator evaluation; evaluate on the arm with:\n"
              f"  lerobot eval policy={plan.output_dir} robot=xarm7 task={task}")
    if code != 0 or not plan.has_env:
        return code
    from lfs_lerobot.protocol import run_protocol

    metric, max_return = plan.eval_preset.get("metric", "return"), plan.eval_preset.get("max_return")
    one = shlex.join(["lerobot-eval", "--policy.path=CHECKPOINT", *plan.lerobot_eval_args()])
    print(f"Evaluating the checkpoints with LeRobot's evaluation loop in this process; for one checkpoint "
          f"that is the same as:\n  {one}\n", flush=True)
    run_protocol(plan.output_dir, plan.dataset.metadata["env"], plan.eval_episodes, plan.seed_eval,
                 plan.steps_per_epoch, metric, max_return, plan.values.get("device"))
    return 0
