"""What every evaluation result records about how it was made, so a number can be traced and redone:
the evaluation seeds, the test domain (`distraction`, and `background_dir` for video), the checkpoint's
hash, the training dataset's content fingerprint, the pre-trained encoder (its name, source, weights
hash, license: the checkpoint's encoder.json), and the versions of lfs-lerobot, LeRobot, torch, MuJoCo,
dm_control and gymnasium-robotics, and the machine it ran on (`machine()`: what a later run's time
estimate can compare with)."""

from __future__ import annotations

import hashlib
import json
import os
import platform
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from lfs_lerobot.encoders.spec import read_record
from lfs_lerobot.fingerprint import dataset_fingerprint
from lfs_lerobot.hashing import sha256_file

DISTRIBUTIONS = {"lfs_lerobot": "lerobot_policy_lfs", "lerobot": "lerobot", "torch": "torch",
                 "mujoco": "mujoco", "dm_control": "dm-control", "gymnasium_robotics": "gymnasium-robotics"}


def versions() -> dict[str, str | None]:
    found: dict[str, str | None] = {}
    for name, distribution in DISTRIBUTIONS.items():
        try:
            found[name] = metadata.version(distribution)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


# The CPU instructions a training step's speed depends on (docs/performance.md: bf16 runs natively only
# with AVX512-BF16 or AMX).
CPU_FLAGS = ("avx2", "avx512f", "avx512_bf16", "amx_tile")


def machine(cpuinfo: Path = Path("/proc/cpuinfo")) -> dict[str, Any]:
    """The machine a record was made on: its CPU model, cores (those this process may use) and the
    instructions of CPU_FLAGS it has (Linux's cpuinfo; elsewhere the model only), and its GPU where torch
    sees one. Two records with equal machines were made on the same kind of machine."""
    model, flags = "", set()
    try:
        for line in cpuinfo.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and not model:
                model = value.strip()
            elif key.strip() == "flags" and not flags:
                flags = set(value.split())
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    found: dict[str, Any] = {"cpu": model or platform.processor() or platform.machine(), "cores": cores,
                             "cpu_flags": [flag for flag in CPU_FLAGS if flag in flags]}
    torch = sys.modules.get("torch")  # only where it is loaded already: a record of a run that used it
    if torch is not None and torch.cuda.is_available():
        found["gpu"] = torch.cuda.get_device_name()
    return found


def checkpoint_sha256(model_dir: Path) -> str:
    """sha256 over (name, sha256) of every file of a pretrained_model folder (weights, config, processors)."""
    digest = hashlib.sha256()
    for path in sorted(p for p in Path(model_dir).rglob("*") if p.is_file()):
        digest.update(f"{path.relative_to(model_dir).as_posix()}:{sha256_file(path)}\n".encode())
    return digest.hexdigest()


def trained_on(model_dir: Path) -> Path | None:
    """The dataset folder the checkpoint was trained on (its train_config.json), if it is here."""
    config = Path(model_dir) / "train_config.json"
    if not config.is_file():
        return None
    root = (json.loads(config.read_text()).get("dataset") or {}).get("root")
    return Path(root) if root and Path(root, "meta", "info.json").is_file() else None


def trained_precision(model_dir: Path) -> str:
    """"bf16" when the checkpoint was trained with LeRobot's mixed precision (use_amp), else "fp32"."""
    config = Path(model_dir) / "config.json"
    return "bf16" if config.is_file() and json.loads(config.read_text()).get("use_amp") else "fp32"


def encoder_record(model_dir: Path | None) -> dict[str, Any]:
    """{"encoder": the checkpoint's encoder record} for a policy on a pre-trained encoder, else {}."""
    record = read_record(model_dir) if model_dir is not None else None
    return {"encoder": record} if record else {}


def dataset_record(root: Path | None) -> dict[str, Any]:
    if root is None:
        return {"dataset_root": None, "dataset_fingerprint": None}
    return {"dataset_root": str(root), "dataset_fingerprint": dataset_fingerprint(root)}


def test_domain(env: dict[str, Any]) -> dict[str, Any]:
    """The test domain of evaluation env settings: {"distraction": ...} (+ "background_dir" for video)."""
    domain = {"distraction": env.get("distraction", "none")}
    if env.get("background_dir") is not None:
        domain["background_dir"] = str(env["background_dir"])
    return domain


def provenance(eval_seeds: list[int] | None, model_dir: Path | None = None,
               dataset_root: Path | None = None, domain: dict[str, Any] | None = None) -> dict[str, Any]:
    """The provenance block of one evaluation result: the checkpoint's fields when `model_dir` is given
    (`dataset_root` then defaults to the dataset it was trained on); `domain`: `test_domain(env)` of
    the evaluation env (default: no distraction)."""
    record: dict[str, Any] = {"eval_seeds": eval_seeds, **(domain or {"distraction": "none"})}
    if model_dir is not None:
        record.update(checkpoint=str(model_dir), checkpoint_sha256=checkpoint_sha256(model_dir),
                      **encoder_record(model_dir))
        dataset_root = dataset_root or trained_on(model_dir)
    return {**record, **dataset_record(dataset_root), "versions": versions(), "machine": machine()}


def eval_seeds_of(eval_args: list[str]) -> list[int]:
    """lerobot-eval's seeds from its flags: `--seed` for the first episode, one more per episode."""
    flags = dict(a[2:].split("=", 1) for a in eval_args if a.startswith("--") and "=" in a)
    first, episodes = int(flags.get("seed", 1000)), int(flags.get("eval.n_episodes", 1))
    return list(range(first, first + episodes))
