"""The paper's evaluation protocol: evaluate every few epochs, report the mean of the 3 best.

`lerobot-train` saves a checkpoint at every evaluation point; each one is then evaluated by
`lerobot-eval` on the same fixed seeds, and the results go to `<run>/protocol.json`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from lfs_lerobot.lerobot_scripts import run_script

TOP_K = 3


def checkpoints(run_dir: Path) -> list[Path]:
    """The run's saved pretrained models, oldest first."""
    found = [p for p in (run_dir / "checkpoints").iterdir() if p.name.isdigit()]
    return [p / "pretrained_model" for p in sorted(found, key=lambda p: int(p.name))]


def evaluate_checkpoints(run_dir: Path, eval_args: list[str], steps_per_epoch: float) -> list[dict[str, Any]]:
    """lerobot-eval on every checkpoint with the same `eval_args` (env, episodes, seed)."""
    results = []
    for model in checkpoints(run_dir):
        step = int(model.parent.name)
        out = run_dir / "protocol" / f"step_{step:06d}"
        info_file = out / "eval_info.json"
        if not info_file.is_file():  # a re-run after an interruption skips finished evaluations
            code = run_script("lerobot-eval", [f"--policy.path={model}", *eval_args, f"--output_dir={out}"])
            if code != 0:
                raise RuntimeError(f"lerobot-eval failed on {model} (exit {code}).")
        overall = json.loads(info_file.read_text())["overall"]
        results.append({"step": step, "epoch": round(step / steps_per_epoch, 2),
                        "return": overall["avg_sum_reward"], "success": overall["pc_success"] / 100,
                        "episodes": overall["n_episodes"]})
    return results


def summarize(results: list[dict[str, Any]], metric: str, max_return: float | None) -> dict[str, Any]:
    """Mean of the TOP_K best evaluations of `metric` ("return" or "success")."""
    best = sorted((r[metric] for r in results), reverse=True)[:TOP_K]
    summary = {"metric": metric, "top_k": TOP_K, "top_k_mean": sum(best) / len(best), "evaluations": results}
    if metric == "return" and max_return:
        summary["normalized_top_k_mean"] = summary["top_k_mean"] / max_return
    return summary


def report(summary: dict[str, Any]) -> str:
    lines = [f"{'step':>8} {'epoch':>7} {'return':>9} {'success':>8}"]
    lines += [f"{r['step']:>8} {r['epoch']:>7} {r['return']:>9.1f} {100 * r['success']:>7.0f}%"
              for r in summary["evaluations"]]
    value = summary["top_k_mean"]
    shown = f"{100 * value:.1f}%" if summary["metric"] == "success" else f"{value:.1f}"
    line = f"mean of the {summary['top_k']} best evaluations ({summary['metric']}): {shown}"
    if "normalized_top_k_mean" in summary:
        line += f"  (normalized: {summary['normalized_top_k_mean']:.3f})"
    return "\n".join([*lines, line])


def run_protocol(run_dir: Path, eval_args: list[str], steps_per_epoch: float, metric: str,
                 max_return: float | None) -> dict[str, Any]:
    summary = summarize(evaluate_checkpoints(run_dir, eval_args, steps_per_epoch), metric, max_return)
    (run_dir / "protocol.json").write_text(json.dumps(summary, indent=2))
    print("\n" + report(summary) + f"\n(written to {run_dir / 'protocol.json'})")
    return summary
