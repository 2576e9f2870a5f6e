"""`python -m lfs_lerobot.analysis.export_sac dataset=<preset> [episodes=100]`: train (or reuse the
cached) SAC expert of a dataset preset, measure its returns on the evaluation seeds, and write it
into the package's shipped actors (lfs_lerobot/oracles/sac_actors/) with its manifest entry."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import torch

from lfs_lerobot.analysis.learnability import true_state_episodes
from lfs_lerobot.hashing import sha256_file
from lfs_lerobot.oracles.sac import SacOracle, trainer_hyperparameters
from lfs_lerobot.oracles.shipped import ACTORS_DIR, MANIFEST, manifest
from lfs_lerobot.presets import load_preset
from lfs_lerobot.protocol import FIRST_EVAL_SEED


def export(oracle: SacOracle, returns: list[float], command: str,
           folder: Path = ACTORS_DIR) -> dict[str, Any]:
    """Write `oracle`'s actor (weights only) and its manifest entry, each atomically."""
    folder.mkdir(parents=True, exist_ok=True)
    settings = oracle.settings()
    name = f"{settings['task']}.pt"
    tmp = folder / f"{name}.tmp"
    torch.save({"actor": oracle.actor.state_dict(), "state_dim": oracle.actor.net[0].in_features,
                "action_dim": oracle.actor.net[-1].out_features // 2, "settings": settings}, tmp)
    os.replace(tmp, folder / name)
    entry = {"file": name, "sha256": sha256_file(folder / name), "settings": settings,
             "trainer": trainer_hyperparameters(oracle.trainer), "exported_by": command,
             "returns": {"mean": sum(returns) / len(returns), "min": min(returns), "max": max(returns),
                         "episodes": len(returns), "first_seed": FIRST_EVAL_SEED}}
    entries = {**manifest(folder), settings["task"]: entry}
    tmp_manifest = folder / f"{MANIFEST}.tmp"
    tmp_manifest.write_text(json.dumps(entries, indent=2, sort_keys=True) + "\n")
    os.replace(tmp_manifest, folder / MANIFEST)
    return entry


def main(argv: list[str]) -> None:
    args = dict(arg.split("=", 1) for arg in argv)
    preset = load_preset("dataset", args["dataset"])
    spec = {k: v for k, v in preset["oracle"].items() if k not in ("kind", "source")}
    oracle = SacOracle(**spec, source="train")
    returns, _ = true_state_episodes(oracle.act, preset["env"], int(args.get("episodes", 100)))
    command = "python -m lfs_lerobot.analysis.export_sac " + " ".join(argv)
    print(json.dumps(export(oracle, returns, command), indent=2))


if __name__ == "__main__":
    main(sys.argv[1:])
