"""`lerobot train policy=<preset> dataset=<preset> [key=value ...] [--lerobot.flag=value ...]`.

Every value of a run has one home for its default and a fixed order of overrides, later ones winning:
the dataclass default (the policy type's config, `TrainingConfig` here, `protocol.ProtocolConfig`),
the policy preset, the dataset preset, the command line. `TrainPlan.settings` records, per value,
which of them it came from; `explain=true` (or `--help` with policy= and dataset=) prints them.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lerobot.configs import PreTrainedConfig

from lfs_lerobot import estimate, hub, protocol, train_loss
from lfs_lerobot.cli.args import Command, as_bool, as_float, as_int, as_precision, flag_value
from lfs_lerobot.cli.resolve import DatasetRef, collect_command, env_settings, resolve_dataset
from lfs_lerobot.cli.resolve import dataset_preset as dataset_preset_of
from lfs_lerobot.encoders.spec import absolute, parse_encoder
from lfs_lerobot.lerobot_scripts import run_script
from lfs_lerobot.plugin import register_all
from lfs_lerobot.policies.lfs.configuration_lfs import LfsConfig
from lfs_lerobot.policies.pretrained.configuration_pretrained import PRETRAINED_TYPES
from lfs_lerobot.presets import PresetError, load_preset
from lfs_lerobot.protocol import ProtocolConfig, Schedule
from lfs_lerobot.provenance import CPU_FLAGS, machine

COMMAND = Command(
    name="train",
    summary="Train a policy preset on a dataset preset with `lerobot-train`, evaluating it in the "
    "simulator the dataset was recorded in. protocol=paper (the default) evaluates every "
    "eval_every_epochs epochs with `lerobot-eval` and reports the mean of the 3 best evaluations; "
    "protocol=final evaluates the last checkpoint only, on the same fixed seeds.",
    keys={
        "policy": "policy preset",
        "dataset": "dataset preset, or a Hub dataset id owner/name made by `lerobot collect` / `record` "
                   "(LeRobot's copy in $HF_LEROBOT_HOME, downloaded unless HF_HUB_OFFLINE=1; docs/hub.md)",
        "root": "dataset folder (default: $HF_LEROBOT_HOME/lfs/<dataset>[-overrides])",
        "image_size": "select the dataset collected at this frame size",
        "episode_length": "select the dataset collected with this episode length",
        "render_quality": "select the dataset collected with this render setting (default or fast)",
        "output_dir": "run folder (default: runs/<policy>-<dataset>-seed<seed>)",
        "seed": "training seed",
        "steps": "optimizer steps (default: from epochs)",
        "epochs": "passes over the dataset, converted to steps",
        "batch_size": "batch size",
        "num_workers": "data loader workers",
        "lr": "learning rate",
        "camera": "camera to train on (default: the dataset's first)",
        "device": "cpu, cuda or mps (default: LeRobot's choice)",
        "precision": "fp32 (default) or bf16: LeRobot's mixed precision (--policy.use_amp=true; bf16 "
                     "autocast on a CPU with bf16 support); recorded in protocol.json's provenance",
        "protocol": "paper (evaluate every eval_every_epochs, top-3 mean) or final (once, at the end)",
        "eval_every_epochs": "epochs between evaluations, with protocol=paper",
        "eval_episodes": "episodes per evaluation",
        "encoder": "policy=frozen / frozen_ft / frozen_ft_aug: the encoder, timm:<model>, hf:<repo id or "
                   "folder> (the hf extra), <module>:<factory> or <file.py>:<factory> "
                   "(docs/benchmark_your_representation.md), or pvr, mvp, r3m",
        "encoder_feature": "hf: encoders: pooler_output (default where the model has one), cls or mean",
        "encoder_weights": "pre-trained encoders: the checkpoint in its published format (PVR fused: a "
                           "folder of its files; timm, hf, factories: a state dict; default: download the "
                           "published file, timm's or the Hub's weights)",
        "random_weights": "pre-trained encoders: true runs with a random encoder (marked in config.json)",
        "explain": "true: print every value of the run and where it came from, then stop",
        "frame_cache": "true (default): decode each video once, whole, and train on frames read from "
                       "that cache (lfs_lerobot/frame_cache.py; the same frames); false: seek in the video",
        "push": "true: LeRobot pushes the trained policy to the Hub at the end (--policy.push_to_hub=true; "
                "needs repo_id= or $HF_USER; docs/hub.md)",
        "repo_id": "with push=true: the policy's Hub id (default: $HF_USER/<run folder name>)",
        "resume": "true: continue the interrupted run in output_dir from its last checkpoint (LeRobot's "
                  "--resume=true), then evaluate the checkpoints not yet evaluated; the same other keys",
    },
    required=("policy", "dataset"),
    passthrough="lerobot-train",
    epilog="Defaults: the policy type's config dataclass (e.g. LfsAugConfig in "
    "lfs_lerobot/policies/lfs/configuration_lfs.py), TrainingConfig (lfs_lerobot/cli/train.py) and "
    "ProtocolConfig (lfs_lerobot/protocol.py); the policy preset, then the dataset preset, then the "
    "command line override them. With policy= and dataset=, --help (or explain=true) lists every value "
    "of that run and where it came from.",
    # output_dir: a new folder, or with resume=true a run's (checked in `run`); root=: resolve_dataset
    # names the collect command.
)


@dataclass
class TrainingConfig:
    """`lerobot-train` fields whose defaults here differ from LeRobot's, or that name the run."""

    # Samples per optimizer step (PVR's BC setup; LeRobot's default is 8).
    batch_size: int = 256
    # Data-loader worker processes (LeRobot's default is 4).
    num_workers: int = 2
    # Training seed (LeRobot's default); part of the default run folder's name.
    seed: int = 1000


COMMAND_LINE = "command line"
# Runs of at least this many steps train the LfS ConvNet compiled (LfsConfig.compile_encoder): its
# one-time compile (about a minute on CPU) is repaid within a few hundred steps at 84 px
# (docs/results/speed.md); the tests' short runs stay uncompiled.
COMPILE_MIN_STEPS = 1000
# key=value -> policy field (--policy.<field>)
POLICY_KEYS = {"lr": ("lr", as_float), "camera": ("image_key", None), "device": ("device", None),
               "precision": ("use_amp", as_precision)}
TRAINING_KEYS = ("batch_size", "num_workers", "seed")
PROTOCOL_KEYS = ("protocol", "epochs", "eval_every_epochs", "eval_episodes")
# A dataset preset's `eval:` section -> ProtocolConfig fields.
EVAL_SECTION = {"episodes": "eval_episodes", "metric": "metric", "max_return": "max_return"}
PROTOCOL_FIELDS = {f.name for f in dataclasses.fields(ProtocolConfig)}


@dataclass
class Setting:
    value: Any
    source: str  # "LfsAugConfig default", "policy preset lfs_aug", "dataset preset ...", "command line"
    is_default: bool = False  # a dataclass default (a policy field at its default needs no flag)


def defaults(config_class: type, own_fields_only: bool = False) -> dict[str, Any]:
    """The dataclass defaults of `config_class`; `own_fields_only`: only fields this package declares."""
    ours = set()
    for cls in config_class.__mro__:
        if cls.__module__.startswith("lfs_lerobot."):
            ours |= set(vars(cls).get("__annotations__", {}))
    values = {}
    for f in dataclasses.fields(config_class):
        if own_fields_only and f.name not in ours:
            continue
        if f.default is not dataclasses.MISSING:
            values[f.name] = f.default
        elif f.default_factory is not dataclasses.MISSING:
            values[f.name] = f.default_factory()
    return values


ENCODER_KEYS = ("encoder", "encoder_feature", "encoder_weights", "random_weights")


def is_pretrained_type(policy_type: str) -> bool:
    return policy_type.split("_")[0] in PRETRAINED_TYPES


def encoder_overrides(policy_type: str, values: dict[str, str]) -> dict[str, object]:
    """`encoder=` / `encoder_feature=` / `encoder_weights=` / `random_weights=` as policy fields, for the
    pre-trained-encoder types only (`encoder=`: the `frozen` types')."""
    wanted = [key for key in ENCODER_KEYS if key in values]
    if not wanted:
        return {}
    if not is_pretrained_type(policy_type):
        raise PresetError(f"{' and '.join(wanted)} apply to pre-trained-encoder policies "
                          f"({', '.join(PRETRAINED_TYPES)} and their _ft / _ft_aug variants), "
                          f"not {policy_type}.")
    overrides: dict[str, object] = {}
    if "encoder" in values:
        if policy_type.split("_")[0] != "frozen":
            raise PresetError(f"encoder={values['encoder']}: picks the encoder of policy types frozen, "
                              f"frozen_ft and frozen_ft_aug; {policy_type} has its own.")
        overrides["encoder"] = absolute(values["encoder"])
    if "encoder_feature" in values:
        overrides["encoder_feature"] = values["encoder_feature"]
    if "encoder_weights" in values:
        path = Path(values["encoder_weights"]).expanduser().resolve()
        if not path.exists():
            raise PresetError(f"encoder_weights={values['encoder_weights']}: no such file or folder.")
        overrides["encoder_weights"] = str(path)
    if as_bool(values, "random_weights", False):
        overrides["random_weights"] = True
    return overrides


def dataset_cameras(dataset: DatasetRef) -> list[str]:
    """The camera names of a dataset (from LeRobot's info.json: observation.images.<camera>)."""
    info = json.loads((dataset.root / "meta" / "info.json").read_text())
    prefix = "observation.images."
    return [key[len(prefix):] for key in info.get("features", {}) if key.startswith(prefix)]


class RunSettings:
    """Every value of a run from the presets and the command line, each with where it came from.

    Sections: `policy` (fields of the policy config, --policy.<field>), `training` (lerobot-train fields,
    --<field>), `protocol` (ProtocolConfig fields). Needs the presets only, not the dataset folder.
    """

    def __init__(self, values: dict[str, str]):
        register_all()  # the policy types' configs, also when called outside `lerobot` (scripts, tests)
        self.policy_preset, self.dataset_preset = values["policy"], dataset_preset_of(values)
        policy_preset = load_preset("policy", self.policy_preset)
        dataset_preset = load_preset("dataset", self.dataset_preset)
        presets = [(f"policy preset {self.policy_preset}", policy_preset),
                   (f"dataset preset {self.dataset_preset}", dataset_preset)]

        policy_type = policy_preset["policy"]["type"]
        self.config_class = PreTrainedConfig.get_choice_class(policy_type)
        name = self.config_class.__name__
        self.policy = {"type": Setting(policy_type, presets[0][0])}
        self.policy |= self._defaults(defaults(self.config_class, own_fields_only=True), f"{name} default")
        valid = set(defaults(self.config_class))
        for source, preset in presets:
            fields_ = {k: v for k, v in preset.get("policy", {}).items() if k != "type"}
            unknown = sorted(set(fields_) - valid)
            if unknown:
                raise PresetError(f"The {source} sets {', '.join(unknown)}: not fields of {name}.")
            self._layer(self.policy, fields_, source)
        cli = {field: parse(values, key, None) if parse else values[key]
               for key, (field, parse) in POLICY_KEYS.items() if key in values}
        self._layer(self.policy, cli | encoder_overrides(policy_type, values), COMMAND_LINE)
        if is_pretrained_type(policy_type):
            self._check_encoder()

        self.training = self._defaults(defaults(TrainingConfig), "TrainingConfig default")
        self.protocol = self._defaults(defaults(ProtocolConfig), "ProtocolConfig default")
        for source, preset in presets:
            train = preset.get("train", {})
            self._layer(self.protocol, {k: v for k, v in train.items() if k in PROTOCOL_FIELDS}, source)
            self._layer(self.training, {k: v for k, v in train.items() if k not in PROTOCOL_FIELDS}, source)
        evaluation = dataset_preset.get("eval", {})
        unknown = sorted(set(evaluation) - set(EVAL_SECTION))
        if unknown:
            raise PresetError(f"The dataset preset {self.dataset_preset} has eval keys {', '.join(unknown)}; "
                              f"valid: {', '.join(EVAL_SECTION)}.")
        self._layer(self.protocol, {EVAL_SECTION[k]: v for k, v in evaluation.items()}, presets[1][0])
        self._layer(self.training, {k: as_int(values, k) for k in TRAINING_KEYS if k in values}, COMMAND_LINE)
        cli = {k: values[k] if k == "protocol" else as_int(values, k) for k in PROTOCOL_KEYS if k in values}
        self._layer(self.protocol, cli, COMMAND_LINE)

    def encoder_options(self) -> dict[str, Any]:
        """The pre-trained encoder's policy fields (registry.check_options / probe's arguments)."""
        get = {k: s.value for k, s in self.policy.items()}
        return {"spec": get["encoder"], "weights": get.get("encoder_weights"),
                "random_weights": bool(get.get("random_weights")), "feature": get.get("encoder_feature")}

    def _check_encoder(self) -> None:
        encoder = self.policy["encoder"].value
        if not encoder:
            raise PresetError(f"policy={self.policy_preset} needs encoder=: timm:<model>, hf:<repo id or "
                              "folder>, <module>:<factory>, pvr, mvp or r3m.")
        from lfs_lerobot.encoders.registry import check_options  # deferred: torch, timm

        check_options(**self.encoder_options())

    @staticmethod
    def _defaults(values: dict[str, Any], source: str) -> dict[str, Setting]:
        return {k: Setting(v, source, is_default=True) for k, v in values.items()}

    @staticmethod
    def _layer(section: dict[str, Setting], values: dict[str, Any], source: str) -> None:
        section.update({k: Setting(v, source) for k, v in values.items()})

    def protocol_config(self) -> ProtocolConfig:
        try:
            return ProtocolConfig(**{k: s.value for k, s in self.protocol.items()})
        except ValueError as error:
            raise PresetError(str(error)) from None


def planned_schedule(settings: RunSettings, config: ProtocolConfig, frames: int,
                     values: dict[str, str]) -> Schedule:
    """The run's steps and evaluation points; long runs train the ConvNet compiled (COMPILE_MIN_STEPS)."""
    try:
        schedule = protocol.schedule(config, frames, settings.training["batch_size"].value,
                                     as_int(values, "steps"))
    except ValueError as error:
        raise PresetError(str(error)) from None
    compiled = settings.policy.get("compile_encoder")
    if compiled is not None and compiled.is_default and schedule.steps >= COMPILE_MIN_STEPS:
        settings.policy["compile_encoder"] = Setting(
            True, f"lerobot train: on for runs of >= {COMPILE_MIN_STEPS} steps (COMPILE_MIN_STEPS)")
    return schedule


class TrainPlan:
    """Everything `lerobot train` resolves from presets, overrides and the dataset."""

    def __init__(self, values: dict[str, str]):
        self.values = values
        self.settings = RunSettings(values)
        self.dataset: DatasetRef = resolve_dataset(values)
        self.has_env = bool(self.dataset.metadata.get("env"))  # none for data recorded on the real arm
        if not self.has_env:
            self.settings.protocol["protocol"] = Setting("final", "the dataset has no simulator (real arm)")
        self.protocol = self.settings.protocol_config()
        self.frames = sum(e["length"] for e in self.dataset.metadata["episodes"])
        self.schedule: Schedule = planned_schedule(self.settings, self.protocol, self.frames, values)
        self.seed = self.settings.training["seed"].value
        random_weights = self.settings.policy.get("random_weights")
        marker = "-random-weights" if random_weights and random_weights.value else ""
        if "camera" in values:
            cameras = dataset_cameras(self.dataset)
            if values["camera"] not in cameras and values["camera"] not in [f"observation.images.{c}"
                                                                           for c in cameras]:
                raise PresetError(f"camera={values['camera']}: the dataset at {self.dataset.root} has "
                                  f"cameras {', '.join(cameras)}; pass one of them.")
        encoder = self.settings.policy.get("encoder")
        label = values["policy"]
        if "encoder" in values and encoder is not None:
            label += f"-{parse_encoder(encoder.value).label}"
        self.output_dir = Path(values.get("output_dir", f"runs/{label}{marker}-{self.dataset.label}"
                                                        f"-seed{self.seed}"))
        self.frame_cache = as_bool(values, "frame_cache", True)
        self.push = as_bool(values, "push", False)
        if "repo_id" in values and not self.push:
            raise PresetError("repo_id= names the Hub repo push=true pushes the policy to; add push=true.")

    @property
    def policy_repo_id(self) -> str | None:
        """Where LeRobot pushes the policy at the end of training (--policy.repo_id), with push=true."""
        if not self.push:
            return None
        repo_id = hub.repo_id(self.values, self.output_dir.name, push=True)
        if not hub.is_repo_id(repo_id):
            raise PresetError(f"push=true: {repo_id} (from the run folder's name) is not a Hub repo id; pass "
                              "repo_id=<user>/<name>.")
        return repo_id

    def push_flags(self) -> list[str]:
        if self.policy_repo_id is None:
            return ["--policy.push_to_hub=false"]
        return ["--policy.push_to_hub=true", f"--policy.repo_id={self.policy_repo_id}"]

    def plan_lines(self) -> list[str]:
        env = self.dataset.metadata.get("env") or env_settings(self.dataset.name, self.values)
        return plan_lines(self.settings, env, self.schedule, self.protocol, self.frames, self.values,
                          self.has_env)

    @property
    def recorded_env(self) -> dict:
        """The env settings the dataset recorded (none for a dataset without a simulator)."""
        return self.dataset.metadata["env"] or {}

    def env_flags(self) -> list[str]:
        """The evaluation env, rebuilt from the settings the dataset recorded."""
        return [f"--env.{key}={flag_value(value)}" for key, value in self.recorded_env.items()]

    def lerobot_train_args(self) -> list[str]:
        policy = self.settings.policy
        args = [f"--policy.type={policy['type'].value}"]
        args += [f"--policy.{k}={flag_value(s.value)}" for k, s in policy.items()
                 if k != "type" and not s.is_default]
        args += [*self.push_flags(), f"--dataset.repo_id={self.dataset.repo_id}",
                 f"--dataset.root={self.dataset.root}"]
        args += self.env_flags()
        if self.has_env:
            args += protocol.eval_flags(self.protocol.eval_episodes, env=self.recorded_env)
        args += [f"--{k}={flag_value(s.value)}" for k, s in self.settings.training.items() if k != "seed"]
        # Both protocols evaluate the saved checkpoints afterwards with LeRobot's evaluation loop.
        args += protocol.lerobot_train_flags(self.schedule)
        args += [f"--seed={self.seed}", f"--output_dir={self.output_dir}",
                 f"--log_freq={max(1, min(200, self.schedule.steps // 10))}", "--wandb.enable=false"]
        if self.frame_cache:  # workers read the memory-mapped cache, no video decoder: forking is safe
            args.append("--dataloader_multiprocessing_context=fork")
        return args

    def lerobot_eval_args(self) -> list[str]:
        """The fixed evaluation seeds at every evaluation point."""
        args = self.env_flags() + protocol.lerobot_eval_flags(self.protocol.eval_episodes,
                                                              env=self.recorded_env)
        return args + ([f"--policy.device={self.values['device']}"] if "device" in self.values else [])


# ----------------------------------------------------------------------------- explain


def _shown(value: Any) -> str:
    if isinstance(value, enum.Enum):
        return str(value.value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_shown(v)}" for k, v in value.items()) + "}"
    if isinstance(value, float):
        return f"{value:g}"
    return flag_value(value) if value is not None else "None"


def _rows(section: dict[str, Setting]) -> list[str]:
    shown = {k: _shown(s.value) for k, s in section.items()}
    key_width, value_width = max(map(len, shown)), min(24, max(map(len, shown.values())))
    return [f"  {k.ljust(key_width)}  {shown[k].ljust(value_width)}  {s.source}" for k, s in section.items()]


def _steps(steps: list[int]) -> str:
    return ", ".join(map(str, steps)) if len(steps) <= 6 else f"{steps[0]}, {steps[1]}, ..., {steps[-1]}"


def explain(values: dict[str, str]) -> str:
    """Every value of the run and where it came from; the schedule too when the dataset exists, and the
    plan with its estimate (before collection: from the preset's episodes)."""
    try:
        plan: TrainPlan | None = TrainPlan(values)
        settings = plan.settings
    except PresetError as error:  # no dataset yet: the presets' values, without the schedule
        plan, missing, settings = None, str(error), RunSettings(values)
        frames, env = preset_frames(values)
        config = settings.protocol_config()
        schedule = planned_schedule(settings, config, frames, values)
    cls = settings.config_class
    lines = [f"lerobot train policy={settings.policy_preset} dataset={settings.dataset_preset}: every value "
             "and where it came from (later sources override earlier ones: the dataclass default, the policy "
             "preset, the dataset preset, the command line)", "",
             f"policy: --policy.<field>, defaults in {cls.__name__} ({cls.__module__})",
             *_rows(settings.policy),
             "", f"training: --<field> of lerobot-train, defaults in TrainingConfig ({__name__})",
             *_rows(settings.training),
             "", f"protocol: defaults in ProtocolConfig ({protocol.__name__})", *_rows(settings.protocol),
             f"  first evaluation seed {protocol.FIRST_EVAL_SEED} (protocol.FIRST_EVAL_SEED), "
             f"top-{protocol.TOP_K} mean (protocol.TOP_K)", ""]
    if plan is None:
        return "\n".join([*lines, f"schedule: needs the dataset ({missing})", "",
                          f"before collection, from the preset's {frames} frames:",
                          *plan_lines(settings, env, schedule, config, frames, values)])
    s = plan.schedule
    source = COMMAND_LINE if "steps" in values else f"{plan.protocol.epochs} epochs"
    lines += [f"schedule: protocol.schedule, {plan.frames} frames / batch "
              f"{settings.training['batch_size'].value} = {s.steps_per_epoch:.2f} steps per epoch",
              f"  steps         {s.steps}  ({source})",
              f"  evaluated at  {_steps(s.evaluation_steps())}  ({len(s.evaluation_steps())} evaluations, "
              f"protocol={plan.protocol.protocol})",
              "", *plan.plan_lines(),
              "", "Equivalent LeRobot command:",
              "  " + shlex.join(["lerobot-train", *plan.lerobot_train_args()])]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- plan and estimate


def preset_frames(values: dict[str, str]) -> tuple[int, dict[str, Any]]:
    """Before collection: the dataset preset's episodes x episode length, and its env settings."""
    preset = load_preset("dataset", values["dataset"])
    env = env_settings(values["dataset"], values)
    episodes = int((preset.get("collect") or preset.get("record") or {}).get("episodes", 100))
    return episodes * int(env["episode_length"]), env


def gpu_device(settings: RunSettings, values: dict[str, str]) -> str | None:
    """The accelerator the run trains on (device=, else LeRobot's choice), None on the CPU."""
    device = values.get("device")
    if device is None and "device" in settings.policy:
        device = settings.policy["device"].value
    if device is None:
        import torch

        device = "cuda" if torch.cuda.is_available() else "cpu"
    return None if device == "cpu" else device


def run_estimate(settings: RunSettings, env: dict[str, Any], schedule: Schedule, config: ProtocolConfig,
                 has_env: bool = True) -> estimate.Estimate | None:
    """The run's wall time on this project's CPU (lfs_lerobot/estimate.py); None for a policy whose step
    was not measured (the pre-trained encoders)."""
    if not issubclass(settings.config_class, LfsConfig):
        return None
    value = {k: s.value for k, s in settings.policy.items()}
    step_mode = estimate.mode(bool(value.get("use_amp")), bool(value.get("compile_encoder")))
    return estimate.train_estimate(
        schedule.steps, int(env["image_size"]), settings.training["batch_size"].value,
        int(value.get("n_obs_steps", 1)), step_mode, len(schedule.evaluation_steps()) if has_env else 0,
        config.eval_episodes, int(env["episode_length"]), str(env.get("task")),
        str(env.get("render_quality", "default")))


SMALL_SIDE = 84  # the smaller variant: the CPU studies' frame size and rendering
EVALUATIONS_OF_A_SMALL_RUN = 6  # and their evaluations per run


def smaller_variant(values: dict[str, str], env: dict[str, Any], frames: int) -> tuple[dict[str, str], float]:
    """Keys that make the run fit about an hour on this CPU (84 px, fast rendering, then fewer epochs),
    and the variant's estimate."""
    keys = {}
    if int(env["image_size"]) > SMALL_SIDE:
        keys["image_size"] = str(SMALL_SIDE)
    if env.get("render_quality", "default") != "fast":
        keys["render_quality"] = "fast"
    small_env = {**env, "image_size": min(SMALL_SIDE, int(env["image_size"])), "render_quality": "fast"}

    def estimated(changed: dict[str, str]) -> float:
        small = {k: v for k, v in values.items() if k != "root"} | changed
        settings = RunSettings(small)
        config = settings.protocol_config()
        run = run_estimate(settings, small_env, planned_schedule(settings, config, frames, small), config)
        assert run is not None  # the same policy as the run's, which had an estimate
        return run.total_s

    total = estimated(keys)
    if total > estimate.HOUR_S:
        fixed = estimate.CPU.start_s + estimate.CPU.compile_s
        fit = (0.9 * estimate.HOUR_S - fixed) / (total - fixed)
        if "steps" in values:
            keys["steps"] = str(max(1, math.floor(int(values["steps"]) * fit)))
        else:
            epochs = max(1, math.floor(RunSettings(values).protocol_config().epochs * fit))
            keys |= {"epochs": str(epochs),
                     "eval_every_epochs": str(max(1, round(epochs / EVALUATIONS_OF_A_SMALL_RUN)))}
        total = estimated(keys)
    return keys, total


# Without bf16 instructions, bf16 autocast on the CPU is emulated (the measurement: docs/performance.md).
BF16_WITHOUT_INSTRUCTIONS = (
    "warning: precision=bf16 on a CPU without bf16 instructions (neither AVX512-BF16 nor AMX): autocast "
    "emulates bf16, about 5x slower than fp32 (docs/performance.md); pass precision=fp32 on this machine")


def cpu_has_bf16() -> bool:
    """Whether this CPU computes bf16 natively (AVX512-BF16 or AMX), as torch's CPU dispatch sees it."""
    import torch

    names = ("_is_avx512_bf16_supported", "_is_amx_tile_supported")
    probes = [getattr(torch.cpu, name, None) for name in names]
    if not any(probes):
        return True  # a torch without the probes: no claim either way
    return any(probe() for probe in probes if probe is not None)


def plan_lines(settings: RunSettings, env: dict[str, Any], schedule: Schedule, config: ProtocolConfig,
               frames: int, values: dict[str, str], has_env: bool = True) -> list[str]:
    """What the run will do and about how long it takes, printed before it starts."""
    evaluations = len(schedule.evaluation_steps())
    batch = settings.training["batch_size"].value
    evaluated = (f"{evaluations} evaluation(s) x {config.eval_episodes} episodes (protocol={config.protocol})"
                 if has_env else "no simulator evaluation (data of the real arm)")
    lines = [f"plan: {schedule.steps} steps ({frames} frames / batch {batch} = "
             f"{schedule.steps_per_epoch:.2f} steps per epoch), a checkpoint every {schedule.save_every} "
             f"steps, {evaluated}"]
    run = run_estimate(settings, env, schedule, config, has_env)
    if run is None:
        return [*lines, f"estimate: none; lfs_lerobot/estimate.py has the rates of the LfS ConvNet only, not "
                        f"{settings.policy['type'].value}'s"]
    gpu = gpu_device(settings, values)
    where = f"for this project's 2-core CPU only (not measured on {gpu})" if gpu else \
        "on this project's 2-core CPU"
    lines += run.lines(f"estimate {where}, rates in lfs_lerobot/estimate.py")
    here = machine()
    if gpu is None and not estimate.measured_on(here):
        flags = ", ".join(here["cpu_flags"]) or "none of " + ", ".join(CPU_FLAGS)
        lines.append(f"  (rates measured on {estimate.CPU.machine}; this machine: {here['cores']} core(s) of "
                     f"{here['cpu']} ({flags}), so its time may differ several-fold; `lerobot study` times "
                     "its later runs by its finished ones)")
    amp = settings.policy.get("use_amp")
    if amp is not None and amp.value and gpu is None and not cpu_has_bf16():
        lines.append(BF16_WITHOUT_INSTRUCTIONS)
    if run.total_s > estimate.HOUR_S and gpu is None:
        keys, total = smaller_variant(values, env, frames)
        if keys:
            small = {k: v for k, v in values.items() if k != "root"} | keys
            hint = f"; its dataset: `{collect_command(values['dataset'], small)}`" \
                if "image_size" in keys or "render_quality" in keys else ""
            lines.append(f"longer than an hour on a CPU: try the smaller variant first: "
                         f"{' '.join(f'{k}={v}' for k, v in keys.items())} (estimate "
                         f"{estimate.duration(total)}{hint})")
    return lines


# ----------------------------------------------------------------------------- run


def lerobot_train_args(values: dict[str, str]) -> list[str]:
    return TrainPlan(values).lerobot_train_args()


def resume_config(output_dir: Path) -> Path:
    """The last checkpoint's train_config.json: what LeRobot's `--resume=true` continues from."""
    return output_dir / "checkpoints" / "last" / "pretrained_model" / "train_config.json"


def check_output_dir(output_dir: Path, resume: bool) -> None:
    if resume and not resume_config(output_dir).is_file():
        raise PresetError(f"output_dir={output_dir}: no checkpoint to resume there (no "
                          f"{resume_config(output_dir).relative_to(output_dir)}); start the run without "
                          "resume=true.")
    if not resume and output_dir.exists():
        raise PresetError(f"output_dir={output_dir}: it already exists; pass output_dir=<new folder>, or "
                          "resume=true to continue that run.")


def resume_args(plan: TrainPlan) -> list[str] | None:
    """LeRobot's flags that continue the run in `plan.output_dir`, or None when its training finished
    (only evaluations are left). The run must have been started with the settings of `plan`."""
    config_path = resume_config(plan.output_dir)
    started = json.loads(config_path.read_text())
    expected = {"steps": plan.schedule.steps, "save_freq": plan.schedule.save_every, "seed": plan.seed,
                "batch_size": plan.settings.training["batch_size"].value}
    differ = {k: started.get(k) for k, v in expected.items() if started.get(k) != v}
    policy = started.get("policy") or {}
    pushed = policy.get("repo_id") if policy.get("push_to_hub") else None  # LeRobot pushes as it says
    if pushed != plan.policy_repo_id:
        started_push = f"push=true repo_id={pushed}" if pushed else "push=false"
        raise PresetError(f"resume=true: the run in {plan.output_dir} was started with {started_push}; "
                          "resume it with the same push= and repo_id=.")
    if differ:
        raise PresetError(f"resume=true: the run in {plan.output_dir} was started with "
                          + ", ".join(f"{k}={v}" for k, v in differ.items()) + "; these keys give "
                          + ", ".join(f"{k}={expected[k]}" for k in differ)
                          + ". Resume it with the keys it was started with.")
    step_file = config_path.parent.parent / "training_state" / "training_step.json"
    if json.loads(step_file.read_text())["step"] >= plan.schedule.steps:
        return None
    return [f"--config_path={config_path}", "--resume=true"]


# glibc's allocator for lerobot-train and its loader workers: allocations from the heap, never their own
# mmap, and freed memory kept. By default every tensor above glibc's mmap threshold (32 MB at most) is
# mapped on allocation and unmapped on free, so each step's activations and gradients (hundreds of MB at
# batch 256) fault their pages in afresh: a third of training's CPU time was kernel time
# (docs/results/speed.md, "Kernel time"). The heap keeps its peak instead; the numbers do not change.
ALLOCATOR_ENV = {"MALLOC_MMAP_MAX_": "0", "MALLOC_TRIM_THRESHOLD_": str(1 << 40)}


def probe_encoder(plan: TrainPlan) -> None:
    """A timm, hf or factory encoder is built here once, as lerobot-train will build it: a wrong weight
    file, factory contract or unreachable download is then one error (exit 2) before training starts,
    and a download lands in its cache for the run (the built-in encoders check their files in the run)."""
    if not is_pretrained_type(plan.settings.policy["type"].value):
        return
    options = plan.settings.encoder_options()
    if parse_encoder(options["spec"]).source == "builtin":
        return
    from lfs_lerobot.encoders.registry import probe

    policy = plan.settings.policy
    probe(**options, resize=policy["resize_size"].value, crop=policy["crop_size"].value)


def frame_cache_env(on: bool) -> dict[str, str] | None:
    """lerobot-train's environment for `frame_cache=`: off, LFS_FRAME_CACHE=0 where the shell has it on
    (exported for plain lerobot-train), which lerobot-train would otherwise inherit."""
    if on:
        return {"LFS_FRAME_CACHE": "1"}
    return {"LFS_FRAME_CACHE": "0"} if os.environ.get("LFS_FRAME_CACHE") == "1" else None


def run(values: dict[str, str], passthrough: list[str]) -> int:
    if as_bool(values, "explain", False):
        print(explain(values))
        return 0
    resume = as_bool(values, "resume", False)
    if "output_dir" in values:  # before the dataset is resolved: the folder is what was wrong
        check_output_dir(Path(values["output_dir"]).expanduser(), resume)
    plan = TrainPlan(values)
    check_output_dir(plan.output_dir, resume)
    if plan.push:
        hub.check_can_push(plan.policy_repo_id)
    probe_encoder(plan)
    # the frame cache serves the reads; every step's loss is recorded beside the run (train_loss.py)
    env = {**(frame_cache_env(plan.frame_cache) or {}),
           train_loss.ENV: str((plan.output_dir / train_loss.FILE_NAME).resolve()), **ALLOCATOR_ENV}
    args = resume_args(plan) if resume else plan.lerobot_train_args()
    if args is not None:
        print("\n".join(plan.plan_lines()) + ("\n(the whole run; it continues from its last checkpoint)"
                                              if resume else "") + "\n", flush=True)
    if args is None:
        print(f"The run in {plan.output_dir} finished training; evaluating its checkpoints.", flush=True)
        code = 0
    else:
        code = run_script("lerobot-train", args + passthrough, env)
    if code == 0 and not plan.has_env:
        task = plan.dataset.metadata.get("task", "reach")
        print(f"\nRecorded on a real robot, so no simulator evaluation; evaluate on the arm with:\n"
              f"  lerobot eval policy={plan.output_dir} robot=xarm7 task={task}")
    if code != 0 or not plan.has_env:
        return code
    one = shlex.join(["lerobot-eval", "--policy.path=CHECKPOINT", *plan.lerobot_eval_args()])
    print(f"Evaluating the checkpoints with LeRobot's evaluation loop in this process; for one checkpoint "
          f"that is the same as:\n  {one}\n", flush=True)
    protocol.run_protocol(plan.output_dir, plan.dataset.metadata["env"], plan.schedule, plan.protocol,
                          values.get("device"))
    return 0
