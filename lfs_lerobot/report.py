"""The Table 2 report of finished studies: lfs vs lfs_aug per task, mean and 95% confidence interval
over seeds, the difference with its interval, the oracle on the same seeds, the paper's figure
beside each, wall time per run, and PNG plots (learning curves and a bar chart).

Intervals come from SciPy: the mean's is Student's t interval over the seeds' top-k means
(`scipy.stats.t`), the difference's is Welch's (`scipy.stats.ttest_ind(..., equal_var=False)`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

# The paper's Table 2 (BC; LfS without and with random-shift augmentation; 100 demos in simulation,
# 10 / 20 on the robot; top-3 of evaluations every 2 epochs over 100 epochs; 5 seeds).
PAPER_TABLE2 = {
    "adroit_pen": {"lfs": 22.0, "lfs_aug": 74.8},
    "adroit_relocate": {"lfs": 16.9, "lfs_aug": 51.4},
    "dmc_reacher_easy": {"lfs": 261.3, "lfs_aug": 657.4},
    "dmc_walker_stand": {"lfs": 699.0, "lfs_aug": 875.5},
    "dmc_walker_walk": {"lfs": 699.4, "lfs_aug": 791.6},
    "dmc_finger_spin": {"lfs": 647.6, "lfs_aug": 661.4},
    "dmc_cheetah_run": {"lfs": 469.8, "lfs_aug": 448.9},
    "xarm_reach": {"lfs": 80.0, "lfs_aug": 85.0},
    "xarm_pick": {"lfs": 25.0, "lfs_aug": 55.0},
}
POLICIES = ("lfs", "lfs_aug")
CONFIDENCE = 0.95


def mean_interval(values: list[float]) -> tuple[float, float, float]:
    """(mean, low, high): Student's t interval of the mean; a single value has no interval (nan)."""
    mean = float(np.mean(values))
    if len(values) < 2:
        return mean, math.nan, math.nan
    if np.ptp(values) == 0:  # no spread: the t interval is a point
        return mean, mean, mean
    low, high = stats.t.interval(CONFIDENCE, len(values) - 1, loc=mean, scale=stats.sem(values))
    return mean, float(low), float(high)


def difference_interval(treated: list[float], control: list[float]) -> tuple[float, float, float]:
    """(mean(treated) - mean(control), low, high): Welch's t interval of the difference."""
    diff = float(np.mean(treated) - np.mean(control))
    if len(treated) < 2 or len(control) < 2:
        return diff, math.nan, math.nan
    if np.ptp(treated) == 0 and np.ptp(control) == 0:
        return diff, diff, diff
    interval = stats.ttest_ind(treated, control, equal_var=False).confidence_interval(CONFIDENCE)
    return diff, float(interval.low), float(interval.high)


def _scale(metric: str) -> float:
    return 100.0 if metric == "success" else 1.0  # success rates are shown in percent, as the paper


def _fmt(mean: float, low: float, high: float, digits: int = 1) -> str:
    if math.isnan(low):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def task_rows(study: dict[str, Any]) -> dict[str, Any]:
    """The figures of one study (one task): per policy the seeds' top-k means, their mean and
    interval, the difference, the oracle, the wall time and the curves."""
    results = study["results"]
    metric = next(iter(results.values()))[0]["metric"]
    scale = _scale(metric)
    row: dict[str, Any] = {"task": study["study"]["dataset"], "metric": metric, "policies": {}}
    for policy in POLICIES:
        runs = results.get(policy, [])
        values = [r["top_k_mean"] * scale for r in runs]
        row["policies"][policy] = {
            "values": values, "interval": mean_interval(values) if values else None,
            "wall_s": [r.get("wall_s") for r in runs],
            "curves": [[(e["epoch"], e[metric] * scale) for e in r["evaluations"]] for r in runs],
        }
    control, treated = (row["policies"][p]["values"] for p in POLICIES)
    row["difference"] = difference_interval(treated, control) if treated and control else None
    oracle = study.get("oracle")
    row["oracle"] = None if oracle is None else oracle[metric] * scale
    return row


def table(rows: list[dict[str, Any]], scale_note: str) -> str:
    lines = [
        "| task | metric | lfs | lfs_aug | lfs_aug - lfs | oracle (same seeds) | paper lfs | paper lfs_aug "
        "| seeds | wall time / run |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        cells = [row["task"], "success %" if row["metric"] == "success" else "return"]
        for policy in POLICIES:
            interval = row["policies"][policy]["interval"]
            cells.append(_fmt(*interval) if interval else "-")
        cells.append(_fmt(*row["difference"]) if row["difference"] else "-")
        cells.append("-" if row["oracle"] is None else f"{row['oracle']:.1f}")
        paper = PAPER_TABLE2.get(row["task"], {})
        cells += [f"{paper[p]:.1f}" if p in paper else "-" for p in POLICIES]
        seeds = [len(row["policies"][p]["values"]) for p in POLICIES]
        cells.append("/".join(map(str, seeds)))
        walls = [w for p in POLICIES for w in row["policies"][p]["wall_s"] if w]
        cells.append(f"{np.mean(walls) / 60:.0f} min" if walls else "-")
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Each cell: mean over seeds of each run's mean of its 3 best evaluations, with the {CONFIDENCE:.0%} "
        "confidence interval in brackets (Student's t over seeds, `scipy.stats.t`); "
        "lfs_aug - lfs: "
        "difference of the means with Welch's t interval (`scipy.stats.ttest_ind`, unequal variances). "
        "Paper columns: Table 2 of the paper (100 demos, 100 epochs, 5 seeds, GPU). "
        f"This table: {scale_note}",
    ]
    return "\n".join(lines)


def plot_curves(rows: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(rows), figsize=(4.2 * len(rows), 3.2), squeeze=False)
    for ax, row in zip(axes[0], rows, strict=True):
        for policy in POLICIES:
            curves = row["policies"][policy]["curves"]
            if not curves:
                continue
            length = min(len(c) for c in curves)
            epochs = np.array([e for e, _ in curves[0][:length]])
            values = np.array([[v for _, v in c[:length]] for c in curves])
            mean = values.mean(0)
            ax.plot(epochs, mean, marker="o", label=policy)
            if len(curves) > 1:
                ax.fill_between(epochs, values.min(0), values.max(0), alpha=0.2)
        ax.set_title(row["task"])
        ax.set_xlabel("epoch")
        ax.set_ylabel("success %" if row["metric"] == "success" else "return")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle("Metric at every evaluated checkpoint: mean over seeds, band = min-max", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def plot_bars(rows: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(rows), figsize=(3.0 * len(rows), 3.0), squeeze=False)
    for ax, row in zip(axes[0], rows, strict=True):
        for i, policy in enumerate(POLICIES):
            interval = row["policies"][policy]["interval"]
            if not interval:
                continue
            mean, low, high = interval
            err = None if math.isnan(low) else [[mean - low], [high - mean]]
            ax.bar(i, mean, yerr=err, capsize=4, label=policy)
            paper = PAPER_TABLE2.get(row["task"], {}).get(policy)
            if paper is not None:
                ax.plot([i - 0.4, i + 0.4], [paper, paper], "k--", lw=1)
        if row["oracle"] is not None:
            ax.axhline(row["oracle"], color="gray", lw=1, label="oracle")
        ax.set_xticks(range(len(POLICIES)), POLICIES)
        ax.set_title(row["task"], fontsize=9)
    fig.suptitle("Mean and 95% CI over seeds; dashed: the paper's Table 2; gray: oracle", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def write_report(studies: list[dict[str, Any]], out: Path, name: str, command: str, scale_note: str) -> Path:
    """`out/<name>.md` (first line: the command that made it) with `<name>_curves.png` and `_bars.png`."""
    out.mkdir(parents=True, exist_ok=True)
    rows = [task_rows(s) for s in studies]
    curves = plot_curves(rows, out / f"{name}_curves.png")
    bars = plot_bars(rows, out / f"{name}_bars.png")
    text = "\n".join([
        f"Produced by `{command}`",
        "",
        f"# {name}: the paper's Table 2 (BC, LfS without and with augmentation) at a CPU scale",
        "",
        table(rows, scale_note),
        "",
        f"![learning curves]({curves.name})",
        "",
        f"![table as bars]({bars.name})",
        "",
    ])
    path = out / f"{name}.md"
    path.write_text(text)
    (out / f"{name}.json").write_text(json.dumps(rows, indent=2, default=float))
    return path
