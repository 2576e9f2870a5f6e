"""`lerobot study study=<preset> [output_dir=DIR]`: policies x seeds on one dataset, as a table.

Collects the dataset (if needed), trains every policy with every seed through `lerobot train`
(protocol=paper: the mean of the 3 best evaluations), and writes `study.json` and `study.md`.
Re-running it skips finished runs and restarts unfinished ones.
"""

from __future__ import annotations

import json
import shutil
import statistics
import time
from pathlib import Path
from typing import Any

from lfs_lerobot.cli import collect, record, train
from lfs_lerobot.cli.args import Command
from lfs_lerobot.cli.resolve import ENV_OVERRIDES, resolve_dataset
from lfs_lerobot.presets import PresetError, load_preset
from lfs_lerobot.protocol import FIRST_EVAL_SEED, TOP_K
from lfs_lerobot.provenance import dataset_record, versions

COMMAND = Command(
    name="study",
    summary="Train several policy presets with several seeds on one dataset preset and tabulate the "
    "paper's metric (mean of the 3 best evaluations), mean and spread over seeds.",
    keys={
        "study": "study preset",
        "output_dir": "study folder (default: runs/study-<preset>)",
        "root": "dataset folder (default: $HF_LEROBOT_HOME/lfs/<dataset>[-overrides])",
        "device": "cpu, cuda or mps",
    },
    required=("study",),
)


def _strings(section: dict) -> dict[str, str]:
    return {k: str(v).lower() if isinstance(v, bool) else str(v) for k, v in section.items()}


def table(study: dict, results: dict[str, list[dict]]) -> str:
    lines = [f"# {study['description']}", "", "| policy | " + " | ".join(f"seed {s}" for s in study["seeds"])
             + " | mean | std |", "|---" * (len(study["seeds"]) + 3) + "|"]
    for policy, runs in results.items():
        values = [r["top_k_mean"] for r in runs]
        spread = statistics.stdev(values) if len(values) > 1 else 0.0
        lines.append(f"| {policy} | " + " | ".join(f"{v:.1f}" for v in values)
                     + f" | {statistics.mean(values):.1f} | {spread:.1f} |")
    metric = next(iter(results.values()))[0]["metric"]
    lines += ["", f"Metric: {metric}, mean of the {TOP_K} best evaluations of each run."]
    return "\n".join(lines)


def make_dataset(study: dict, data: dict[str, str]) -> bool:
    """Collects the study's dataset with its oracle (`collect:`: keys of `lerobot collect`), or records
    it in the xArm twin (`record:`: keys of `lerobot record`); both resume, or do nothing when the data
    is complete. `data`: those keys, with `dataset` and `root`."""
    if "record" in study:
        task = load_preset("dataset", study["dataset"])["env"]["task"]
        return record.run({"task": task, **{k: v for k, v in data.items() if k != "dataset"}}, []) == 0
    return collect.run(data, []) == 0


def oracle_on_eval_seeds(study: dict, selection: dict[str, str], output_dir: Path) -> dict[str, Any] | None:
    """The dataset's oracle, unperturbed, on the true state, on the runs' evaluation seeds (cached in
    `oracle.json`); None for data without a simulated oracle (teleoperated)."""
    cached = output_dir / "oracle.json"
    if cached.is_file():
        return json.loads(cached.read_text())
    from lfs_lerobot.analysis.learnability import true_state_episodes
    from lfs_lerobot.cli.resolve import resolve_dataset
    from lfs_lerobot.oracles.factory import make_oracle

    dataset = resolve_dataset(selection)
    preset = load_preset("dataset", study["dataset"])
    if "oracle" not in preset or not dataset.metadata.get("env"):
        return None
    default_episodes = preset.get("eval", {}).get("episodes", 10)
    episodes = int(study.get("train", {}).get("eval_episodes", default_episodes))
    oracle = make_oracle(preset["oracle"])
    env = dataset.metadata["env"]
    returns, successes = true_state_episodes(oracle.act, env, episodes, reset=oracle.reset)
    figure = {"return": sum(returns) / episodes, "success": sum(successes) / episodes, "episodes": episodes,
              "first_seed": FIRST_EVAL_SEED, "returns": returns}
    cached.write_text(json.dumps(figure, indent=2))
    return figure


def run(values: dict[str, str], passthrough: list[str]) -> int:
    name = values["study"]
    study = load_preset("study", name)
    output_dir = Path(values.get("output_dir", f"runs/study-{name}"))
    data = {"dataset": study["dataset"], **_strings(study.get("record") or study.get("collect", {}))}
    if "root" in values:
        data["root"] = values["root"]
    if not make_dataset(study, data):
        raise PresetError(f"Making the dataset of study '{name}' failed.")
    selection = {k: v for k, v in data.items() if k in ("dataset", "root", *ENV_OVERRIDES)}
    results: dict[str, list[dict]] = {}
    for seed in study["seeds"]:  # seed-major: a partly finished study already compares the policies
        for policy in study["policies"]:
            run_dir = output_dir / f"{policy}-seed{seed}"
            report = run_dir / "protocol.json"
            if not report.is_file():
                shutil.rmtree(run_dir, ignore_errors=True)  # an unfinished run starts over
                args = {**selection, **_strings(study.get("train", {})), "policy": policy, "seed": str(seed),
                        "output_dir": str(run_dir), "protocol": "paper"}
                if "device" in values:
                    args["device"] = values["device"]
                start = time.time()
                if train.run(args, passthrough) != 0:
                    raise PresetError(f"Training {policy} with seed {seed} failed; see the output above.")
                summary = json.loads(report.read_text())
                report.write_text(json.dumps({**summary, "wall_s": time.time() - start}, indent=2))
            results.setdefault(policy, []).append(json.loads(report.read_text()))
    results = {policy: results[policy] for policy in study["policies"]}
    text = table(study, results)
    (output_dir / "study.md").write_text(text + "\n")
    oracle = oracle_on_eval_seeds(study, selection, output_dir)
    # Each run's protocol.json holds its seeds and checkpoint hashes; the study adds data and versions.
    provenance = {**dataset_record(resolve_dataset(selection).root), "versions": versions()}
    (output_dir / "study.json").write_text(json.dumps({"study": study, "provenance": provenance,
                                                       "results": results, "oracle": oracle}, indent=2))
    print("\n" + text + f"\n\n(written to {output_dir / 'study.md'} and study.json)")
    return 0
