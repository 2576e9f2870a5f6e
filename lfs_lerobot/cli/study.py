"""`lerobot study study=<preset> [output_dir=DIR]`: policies x seeds on one dataset, as a table.

Collects the dataset (if needed), trains every policy with every seed through `lerobot train`
(protocol=paper: the mean of the 3 best evaluations), and writes `study.json` and `study.md`.
Re-running it skips finished runs and restarts unfinished ones.
"""

from __future__ import annotations

import json
import shutil
import statistics
from pathlib import Path

from lfs_lerobot.cli import collect, train
from lfs_lerobot.cli.args import Command
from lfs_lerobot.presets import PresetError, load_preset
from lfs_lerobot.protocol import TOP_K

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


def run(values: dict[str, str], passthrough: list[str]) -> int:
    name = values["study"]
    study = load_preset("study", name)
    output_dir = Path(values.get("output_dir", f"runs/study-{name}"))
    data = {"dataset": study["dataset"], **_strings(study.get("collect", {}))}
    if "root" in values:
        data["root"] = values["root"]
    if collect.run(data, []) != 0:
        raise PresetError(f"Collecting the dataset of study '{name}' failed.")
    selection = {k: v for k, v in data.items() if k in ("dataset", "root", "image_size", "episode_length")}
    results: dict[str, list[dict]] = {}
    for policy in study["policies"]:
        for seed in study["seeds"]:
            run_dir = output_dir / f"{policy}-seed{seed}"
            report = run_dir / "protocol.json"
            if not report.is_file():
                shutil.rmtree(run_dir, ignore_errors=True)  # an unfinished run starts over
                args = {**selection, **_strings(study.get("train", {})), "policy": policy, "seed": str(seed),
                        "output_dir": str(run_dir), "protocol": "paper"}
                if "device" in values:
                    args["device"] = values["device"]
                if train.run(args, passthrough) != 0:
                    raise PresetError(f"Training {policy} with seed {seed} failed; see the output above.")
            results.setdefault(policy, []).append(json.loads(report.read_text()))
    text = table(study, results)
    (output_dir / "study.md").write_text(text + "\n")
    (output_dir / "study.json").write_text(json.dumps({"study": study, "results": results}, indent=2))
    print("\n" + text + f"\n\n(written to {output_dir / 'study.md'} and study.json)")
    return 0
