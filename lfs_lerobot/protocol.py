"""The paper's evaluation protocol: evaluate every few epochs, report the mean of the 3 best.

`lerobot-train` saves a checkpoint at every evaluation point; each one is then evaluated by
LeRobot's evaluation loop (lfs_lerobot/evaluation.py: one process, envs across the cores) on the
same fixed seeds, and the results go to `<run>/protocol.json`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from lfs_lerobot.evaluation import Evaluator

TOP_K = 3


def checkpoints(run_dir: Path) -> list[Path]:
    """The run's saved pretrained models, oldest first."""
    found = [p for p in (run_dir / "checkpoints").iterdir() if p.name.isdigit()]
    return [p / "pretrained_model" for p in sorted(found, key=lambda p: int(p.name))]


def evaluate_checkpoints(run_dir: Path, env: dict[str, Any], episodes: int, seed: int, steps_per_epoch: float,
                         device: str | None = None) -> list[dict[str, Any]]:
    """Every checkpoint on the same `episodes` episodes seeded `seed`, `seed + 1`, ... in `env`."""
    results = []
    evaluator: Evaluator | None = None  # made at the first checkpoint not yet evaluated
    try:
        for model in checkpoints(run_dir):
            step = int(model.parent.name)
            out = run_dir / "protocol" / f"step_{step:06d}"
            if not (out / "eval_info.json").is_file():  # a re-run after an interruption skips finished ones
                evaluator = evaluator or Evaluator(env, episodes, seed, device=device)
                evaluator.evaluate(model, out)
            results.append(_result(out / "eval_info.json", step, steps_per_epoch))
    finally:
        if evaluator is not None:
            evaluator.close()
    return results


def _result(info_file: Path, step: int, steps_per_epoch: float) -> dict[str, Any]:
    overall = json.loads(info_file.read_text())["overall"]
    return {"step": step, "epoch": round(step / steps_per_epoch, 2),
            "return": overall["avg_sum_reward"], "success": overall["pc_success"] / 100,
            "episodes": overall["n_episodes"]}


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


def run_protocol(run_dir: Path, env: dict[str, Any], episodes: int, seed: int, steps_per_epoch: float,
                 metric: str, max_return: float | None, device: str | None = None) -> dict[str, Any]:
    results = evaluate_checkpoints(run_dir, env, episodes, seed, steps_per_epoch, device)
    summary = summarize(results, metric, max_return)
    (run_dir / "protocol.json").write_text(json.dumps(summary, indent=2))
    print("\n" + report(summary) + f"\n(written to {run_dir / 'protocol.json'})")
    return summary
