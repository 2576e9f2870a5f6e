"""The reports of finished studies, each a Markdown file with PNG plots:

- Table 2 (`write_report`): lfs vs lfs_aug per task, mean and 95% confidence interval over seeds, the
  difference with its interval, the oracle on the same seeds, the paper's figure beside each, wall time
  per run, learning curves and a bar chart;
- Table 3 (`write_robustness_report`, studies with `eval_domains`): normalized return per policy clean
  and in each test domain, pooled over the tasks' runs, with the paper's figures beside, per task too,
  a bar chart and a grid of the test domains' frames;
- data efficiency (`write_data_efficiency_report`, studies with two or more `demos`): normalized return
  against the number of demonstrations per policy, as a table and a line plot.

Intervals come from SciPy: the mean's is Student's t interval over the runs' top-k means
(`scipy.stats.t`), the difference's is Welch's (`scipy.stats.ttest_ind(..., equal_var=False)`).
Each report states the total wall time of the study's runs (their recorded `wall_s`: training with its
clean evaluations, plus the test-domain evaluations).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from lfs_lerobot.presets import DEFAULT_PRECISION, precision_of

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


def metric_scale(metric: str) -> float:
    return 100.0 if metric == "success" else 1.0  # success rates are shown in percent, as the paper


def encoder_records(runs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The pre-trained encoder records of a policy's runs (their provenance's `encoder`), where present."""
    return [r["provenance"]["encoder"] for r in runs if (r.get("provenance") or {}).get("encoder")]


def encoder_note(runs: list[dict[str, Any]], policy: str = "") -> str | None:
    """The pre-trained encoder of a policy's runs, from their provenance (the checkpoint's encoder.json):
    its name (unless the policy is named by it), its weights' sha256 (first 12 digits; random ones said
    so) and license, where known."""
    record = next(iter(encoder_records(runs)), None)
    if not record:
        return None
    sha = record.get("weights_sha256")
    weights = ("random weights" if record.get("random_weights") else "weights") + \
        (f" sha256 {sha[:12]}" if sha else " unknown")
    name = [] if record.get("encoder") == policy else [str(record.get("encoder"))]
    return "; ".join([*name, weights, f"license: {record.get('license') or 'unknown'}"])


def policy_labels(studies: list[dict[str, Any]]) -> dict[str, str]:
    """policy -> its row label: the policy, and its encoder's note where it has one."""
    labels: dict[str, str] = {}
    for study in studies:
        for policy, runs in study["results"].items():
            note = encoder_note(runs, policy)
            if note and policy not in labels:
                labels[policy] = f"{policy} ({note})"
    return labels


def fmt_interval(mean: float, low: float, high: float, digits: int = 1) -> str:
    if math.isnan(low):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def scale_label(settings: dict[str, Any]) -> str:
    """A study's training length, resolution, camera, precision and demonstrations, as its Table 2 row is
    labelled: "30 ep, 84 px", "6 ep, 84 px, bf16", "30 ep, 84 px, vil_camera", "30 ep, 84 px, all demos"
    (the expert's failures kept: `keep_only_successful: false`), "300 ep, 84 px, 10 demos" (a study of one
    `demos:` count); empty where the settings name none."""
    train = settings.get("train", {})
    collect = settings.get("collect") or settings.get("record") or {}  # record: the xArm twin's data
    parts = [f"{train['epochs']} ep" if "epochs" in train else "",
             f"{collect['image_size']} px" if "image_size" in collect else "",
             str(train.get("camera", "")),  # unnamed: the dataset's first camera
             precision if (precision := precision_of(settings)) != DEFAULT_PRECISION else "",
             "all demos" if collect.get("keep_only_successful") is False else "",
             f"{demos[0]} demos" if len(demos := settings.get("demos") or []) == 1 else ""]
    return ", ".join(p for p in parts if p)


def row_label(row: dict[str, Any]) -> str:
    return f"{row['task']} ({row['scale']})" if row.get("scale") else row["task"]


def task_rows(study: dict[str, Any]) -> dict[str, Any]:
    """The figures of one study (one task at one scale): per policy the seeds' top-k means, their mean
    and interval, the difference, the oracle, the wall time and the curves."""
    results = study["results"]
    metric = next(iter(results.values()))[0]["metric"]
    scale = metric_scale(metric)
    row: dict[str, Any] = {"task": study["study"]["dataset"], "scale": scale_label(study["study"]),
                           "metric": metric, "policies": {}}
    for policy in POLICIES:
        runs = results.get(policy, [])
        values = [r["top_k_mean"] * scale for r in runs]
        row["policies"][policy] = {
            "values": values, "interval": mean_interval(values) if values else None,
            "wall_s": [r.get("wall_s") for r in runs],
            "curves": [[(e["epoch"], e[metric] * scale) for e in r["evaluations"]] for r in runs],
            # lerobot-train's loss, mean since the previous checkpoint (records from before it: none)
            "losses": [[(e["epoch"], e["train_loss"]) for e in r["evaluations"] if "train_loss" in e]
                       for r in runs],
        }
    row["others"] = {}
    for policy, runs in results.items():  # beside lfs / lfs_aug: pre-trained encoders, other presets
        if policy not in POLICIES:
            values = [r["top_k_mean"] * scale for r in runs]
            note = encoder_note(runs, policy)
            random = any(e.get("random_weights") for e in encoder_records(runs))
            row["others"][policy] = {"values": values, "interval": mean_interval(values) if values else None,
                                     "label": f"{policy} ({note})" if note else policy, "random": random}
    control, treated = (row["policies"][p]["values"] for p in POLICIES)
    row["difference"] = difference_interval(treated, control) if treated and control else None
    oracle = study.get("oracle")
    row["oracle"] = None if oracle is None else oracle[metric] * scale
    return row


def _run_walls(row: dict[str, Any]) -> list[float]:
    """The recorded wall times of a task row's runs (both policies; runs without one left out)."""
    return [w for p in POLICIES for w in row["policies"][p]["wall_s"] if w]


def table(rows: list[dict[str, Any]], scale_note: str) -> str:
    lines = [
        "| task | scale | metric | lfs | lfs_aug | lfs_aug - lfs | oracle (same seeds) | paper lfs "
        "| paper lfs_aug | seeds | wall time / run (median) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        metric = "success %" if row["metric"] == "success" else "return"
        cells = [row["task"], row.get("scale") or "-", metric]
        for policy in POLICIES:
            interval = row["policies"][policy]["interval"]
            cells.append(fmt_interval(*interval) if interval else "-")
        cells.append(fmt_interval(*row["difference"]) if row["difference"] else "-")
        cells.append("-" if row["oracle"] is None else f"{row['oracle']:.1f}")
        paper = PAPER_TABLE2.get(row["task"], {})
        cells += [f"{paper[p]:.1f}" if p in paper else "-" for p in POLICIES]
        seeds = [len(row["policies"][p]["values"]) for p in POLICIES]
        cells.append("/".join(map(str, seeds)))
        walls = _run_walls(row)
        cells.append(f"{np.median(walls) / 60:.0f} min" if walls else "-")  # robust to a resumed run
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Each cell: mean over seeds of each run's mean of its 3 best evaluations, with the {CONFIDENCE:.0%} "
        "confidence interval in brackets (Student's t over seeds, `scipy.stats.t`); "
        "lfs_aug - lfs: "
        "difference of the means with Welch's t interval (`scipy.stats.ttest_ind`, unequal variances). "
        "Oracle: the demonstrations' expert without its collection noise, on the true state and the runs' "
        "evaluation seeds (the twin's: its scripted demonstrator, noise 0; an arm's operator: -). "
        "Paper columns: Table 2 of the paper (100 demos, 100 epochs, 5 seeds, GPU; 256 px, crop 224). "
        "Scale: each row's training epochs, image side, camera (the dataset's first unless named), "
        "precision (fp32 unless named) and demonstrations (the expert's successes only where it has "
        "them, unless \"all demos\"; the dataset preset's count unless one is named). "
        f"This table: {scale_note}",
    ]
    return "\n".join(lines + _between_scales(rows) + _other_policies(rows))


def _between_scales(rows: list[dict[str, Any]]) -> list[str]:
    """For a task with several rows: per policy, each later row's mean minus the task's first row's, with
    Welch's interval (does training longer, or another resolution or precision, change the result?)."""
    pairs = [(first, other) for task in dict.fromkeys(r["task"] for r in rows)
             for first, *later in [[r for r in rows if r["task"] == task]] for other in later]
    if not pairs:
        return []
    lines = ["", "The same task at another scale: per policy, that row's mean minus the task's first row's, "
             "with Welch's 95% interval (an interval that includes 0: no difference measured).", "",
             "| task | scale | against | lfs | lfs_aug |", "|---|---|---|---|---|"]
    for first, other in pairs:
        cells = [other["task"], other["scale"] or "-", first["scale"] or "-"]
        for policy in POLICIES:
            a, b = other["policies"][policy]["values"], first["policies"][policy]["values"]
            cells.append(fmt_interval(*difference_interval(a, b)) if a and b else "-")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _other_policies(rows: list[dict[str, Any]]) -> list[str]:
    """The studies' other policies (pre-trained encoders with their name, weights hash and license)."""
    others = [(row, policy, cell) for row in rows for policy, cell in row.get("others", {}).items()]
    if not others:
        return []
    lines = ["", "Other policies of these studies (a pre-trained encoder: its name; the sha256 of its "
             "weights as trained from; its license), and each against the row's lfs_aug (Welch's 95% "
             "interval):", "", "| task | scale | policy | mean [95% CI] | minus lfs_aug | seeds |",
             "|---|---|---|---|---|---|"]
    for row, _, cell in others:
        aug = row["policies"]["lfs_aug"]["values"]
        versus = fmt_interval(*difference_interval(cell["values"], aug)) if cell["values"] and aug else "-"
        mean = fmt_interval(*cell["interval"]) if cell["interval"] else "-"
        lines.append(f"| {row['task']} | {row.get('scale') or '-'} | {cell['label']} | {mean} | {versus} "
                     f"| {len(cell['values'])} |")
    if any(cell.get("random") for _, _, cell in others):
        lines += ["", "Random weights: the encoder as initialised, never trained (each seed its own draw), a "
                  "random-feature reference for what pre-training adds, not the pre-trained model."]
    return lines


def _band(ax, curves: list[list[tuple[float, float]]], label: str, fmt: str = "-", band_alpha: float = 0.2,
          **style) -> None:
    """Mean over the runs' curves (cut to the shortest) with a min-max band."""
    length = min(len(c) for c in curves)
    epochs = np.array([e for e, _ in curves[0][:length]])
    values = np.array([[v for _, v in c[:length]] for c in curves])
    (line,) = ax.plot(epochs, values.mean(0), fmt, marker="o", label=label, **style)
    if len(curves) > 1:
        ax.fill_between(epochs, values.min(0), values.max(0), color=line.get_color(), alpha=band_alpha)


def plot_curves(rows: list[dict[str, Any]], path: Path) -> Path:
    """A panel per task of the metric at every checkpoint; below it, where the records hold it, the
    training loss over the same epochs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with_loss = any(all(row["policies"][p]["losses"]) and row["policies"][p]["losses"]
                    for row in rows for p in POLICIES)
    panels = 2 if with_loss else 1
    fig, axes = plt.subplots(panels, len(rows), figsize=(max(5.0, 4.2 * len(rows)), 3.2 * panels),
                             squeeze=False, sharex="col")
    for column, row in enumerate(rows):
        ax = axes[0][column]
        for policy in POLICIES:
            if row["policies"][policy]["curves"]:
                _band(ax, row["policies"][policy]["curves"], policy)
        ax.set_title(row_label(row), fontsize=9)
        ax.set_ylabel("success %" if row["metric"] == "success" else "return")
        if with_loss:
            loss_ax = axes[1][column]
            for policy in POLICIES:
                losses = row["policies"][policy]["losses"]
                if losses and all(losses):
                    _band(loss_ax, losses, policy)
            if not loss_ax.lines:
                loss_ax.text(0.5, 0.5, "no training loss recorded", ha="center", va="center",
                             transform=loss_ax.transAxes, fontsize=8)
            loss_ax.set_ylabel("training loss (MSE)")
            loss_ax.set_yscale("log" if loss_ax.lines else "linear")
        for a in axes[:, column]:
            a.grid(alpha=0.3)
            if a.lines:
                a.legend()
        axes[-1][column].set_xlabel("epoch")
    title = "Metric at every evaluated checkpoint"
    if with_loss:
        title += "; below, lerobot-train's loss, mean since the previous checkpoint"
    fig.suptitle(title + ": mean over seeds, band = min-max", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def plot_epochs(rows: list[dict[str, Any]], path: Path) -> Path:
    """A panel per task: each of its rows' curves (one line style per scale, one colour per policy)
    against training epochs, so a reader sees where, if anywhere, lfs_aug overtakes lfs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(dict.fromkeys(r["task"] for r in rows))
    fig, axes = plt.subplots(1, len(tasks), figsize=(max(5.0, 4.2 * len(tasks)), 3.4), squeeze=False)
    styles = ["-", "--", ":", "-."]
    for ax, task in zip(axes[0], tasks, strict=True):
        same = [r for r in rows if r["task"] == task]
        for i, row in enumerate(same):
            for colour, policy in zip(("C0", "C1"), POLICIES, strict=True):
                curves = row["policies"][policy]["curves"]
                if curves:
                    _band(ax, curves, f"{policy} ({row['scale']})" if row["scale"] else policy,
                          styles[i % len(styles)], band_alpha=0.12, color=colour, ms=3)
        paper = PAPER_TABLE2.get(task, {})
        for colour, policy in zip(("C0", "C1"), POLICIES, strict=True):
            if policy in paper:
                ax.axhline(paper[policy], color=colour, lw=0.8, alpha=0.6)
        ax.set_title(task, fontsize=9)
        ax.set_xlabel("epoch")
        ax.set_ylabel("success %" if same[0]["metric"] == "success" else "return")
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)
    fig.suptitle("Metric against training epochs, every scale of each task: mean over seeds, band = min-max; "
                 "thin lines: the paper's Table 2 (100 epochs)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def plot_bars(rows: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(rows), figsize=(max(5.0, 3.0 * len(rows)), 3.0), squeeze=False)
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
        ax.set_title(row_label(row), fontsize=9)
    fig.suptitle("Mean and 95% CI over seeds; dashed: the paper's Table 2; gray: oracle", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def write_report(studies: list[dict[str, Any]], out: Path, name: str, command: str, scale_note: str) -> Path:
    """`out/<name>.md` (first line: the command that made it) with `<name>_curves.png` and `_bars.png`."""
    out.mkdir(parents=True, exist_ok=True)
    rows = [task_rows(s) for s in studies]
    order = list(dict.fromkeys(r["task"] for r in rows))  # a task's scales together, in the order given
    rows.sort(key=lambda r: order.index(r["task"]))
    curves = plot_curves(rows, out / f"{name}_curves.png")
    epochs = plot_epochs(rows, out / f"{name}_epochs.png")
    bars = plot_bars(rows, out / f"{name}_bars.png")
    text = "\n".join([
        f"Produced by `{command}`",
        "",
        f"# {name}: the paper's Table 2 (BC, LfS without and with augmentation) at a CPU scale",
        "",
        table(rows, scale_note),
        "",
        _wall_lines(studies) + " " + _median_total_line(rows),
        "",
        _simulator_line(studies),
        "",
        f"![learning curves]({curves.name})",
        "",
        f"![each task against epochs]({epochs.name})",
        "",
        f"![table as bars]({bars.name})",
        "",
    ])
    path = out / f"{name}.md"
    path.write_text(text)
    (out / f"{name}.json").write_text(json.dumps(rows, indent=2, default=float))
    return path


# ----------------------------------------------------------------------------- Table 3: robustness

# The paper's Table 3 (mean normalized return x 100 of BC policies in DMC-GB's test domains, over 5 seeds
# and 4 DMControl tasks); "best pre-trained" is max(PVR, MVP, R3M). lfs and lfs_aug are in its Figure 5
# only, without figures.
PAPER_TABLE3 = {
    "color_hard": {"lfs_jitter": 53.1, "lfs_overlay": 39.3, "best pre-trained": 37.2},
    "video": {"lfs_jitter": 33.0, "lfs_overlay": 46.6, "best pre-trained": 9.2},
}
DOMAIN_NAMES = {"none": "clean", "color_hard": "color_hard (random colors)", "video": "video (backgrounds)"}
PERCENT = 100.0  # normalized return (return / max_return) is shown x 100, the paper's scale


def study_kind(study: dict[str, Any]) -> str:
    """"robustness" (a study with test domains), "data_efficiency" (with two or more `demos` counts: a
    curve) or "table2" (a study of one count is a Table 2 row at that count)."""
    preset = study["study"]
    if any(d != "none" for d in preset.get("eval_domains", [])):
        return "robustness"
    return "data_efficiency" if len(preset.get("demos") or []) > 1 else "table2"


def study_wall_s(study: dict[str, Any]) -> float:
    """The recorded wall time of every run of a study: training with its clean evaluations, and the
    test-domain evaluations."""
    total = 0.0
    for runs in study["results"].values():
        for run in runs:
            total += (run.get("wall_s") or 0.0) + sum(d.get("wall_s") or 0.0
                                                      for d in run.get("domains", {}).values())
    return total


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.1f} h"


def normalized(run: dict[str, Any], domain: str, max_return: float) -> float:
    """A run's top-k mean return in `domain` ("none": its clean evaluation), PERCENT x return / max_return."""
    value = run["top_k_mean"] if domain == "none" else run["domains"][domain]["top_k_mean"]
    return PERCENT * value / max_return


FLOOR_ROW = "zero actions (floor)"
FLOOR_NOTE = ("zero actions (floor): all-zero actions on the same seeds (true state), what a policy that "
              "ignores its images scores (`floor.json`); all tasks: the mean of the tasks' floors. ")


def floors(studies: list[dict[str, Any]], max_return: float) -> dict[str, Any]:
    """Each task's floor (the study's `floor`, if any) as a normalized return, and their mean ("pooled")."""
    per_task = {s["study"]["dataset"]: PERCENT * s["floor"]["return"] / max_return
                for s in studies if s.get("floor")}
    return {"per_task": per_task, "pooled": float(np.mean(list(per_task.values()))) if per_task else None}


def pool_tasks(per_task: list[list[float]]) -> list[float]:
    """The runs of every task pooled, or none unless every task has the same number of runs: an unfinished
    study would otherwise weigh its finished tasks more, or pool a different set of tasks per column."""
    if not per_task or len({len(v) for v in per_task}) != 1:
        return []
    return [value for values in per_task for value in values]


def robustness_rows(studies: list[dict[str, Any]], max_return: float = 1000.0) -> dict[str, Any]:
    """Per policy and domain the normalized values of every run of every study (task), pooled, with their
    mean and interval; and the same per task; and the tasks' floors."""
    domains = list(studies[0]["study"]["eval_domains"])
    policies = list(dict.fromkeys(p for s in studies for p in s["study"]["policies"]))
    values, per_task = {}, {}
    for study in studies:
        task = study["study"]["dataset"]
        values[task] = {p: {d: [normalized(r, d, max_return) for r in runs] for d in domains}
                        for p, runs in study["results"].items()}
        per_task[task] = {p: {d: mean_interval(v) for d, v in by_domain.items()}
                          for p, by_domain in values[task].items()}
    pooled = {p: {d: pool_tasks([by_policy.get(p, {}).get(d, []) for by_policy in values.values()])
                  for d in domains} for p in policies}
    return {"domains": domains, "policies": policies, "labels": policy_labels(studies),
            "pooled": {p: _intervals(by_domain) for p, by_domain in pooled.items()},
            "per_task": per_task, "floor": floors(studies, max_return)}


def robustness_table(rows: dict[str, Any], tasks: list[str], scale_note: str) -> str:
    domains = rows["domains"]
    tested = [d for d in domains if d in PAPER_TABLE3]
    head = ["policy", *(DOMAIN_NAMES.get(d, d) for d in domains), *(f"paper {d}" for d in tested), "runs"]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    labels = rows.get("labels", {})
    for policy in rows["policies"]:
        cells = [labels.get(policy, policy)]
        for d in domains:
            interval = rows["pooled"][policy][d]["interval"]
            cells.append(fmt_interval(*interval) if interval else "-")
        cells += [f"{PAPER_TABLE3[d][policy]:.1f}" if policy in PAPER_TABLE3[d] else "-" for d in tested]
        cells.append(str(len(rows["pooled"][policy][domains[0]]["values"])))
        lines.append("| " + " | ".join(cells) + " |")
    floor = rows["floor"]
    if floor["pooled"] is not None:
        cells = [FLOOR_ROW, *(f"{floor['pooled']:.1f}" for _ in domains), *("-" for _ in tested), "-"]
        lines.append("| " + " | ".join(cells) + " |")
    best = ["best pre-trained (paper: max of PVR, MVP, R3M)", *("-" for _ in domains),
            *(f"{PAPER_TABLE3[d]['best pre-trained']:.1f}" for d in tested), "-"]
    lines.append("| " + " | ".join(best) + " |")
    lines += [
        "",
        "Normalized return x 100 (return / 1000): each run's mean of its 3 best clean evaluations (clean) "
        "and of the same 3 checkpoints on the same seeds in each test domain; mean over every run of "
        f"{', '.join(tasks)} (tasks x seeds, shown once every task has as many runs) with the "
        f"{CONFIDENCE:.0%} confidence interval in brackets "
        "(Student's t, `scipy.stats.t`). Paper columns: the paper's Table 3 (5 seeds x 4 DMControl tasks, "
        "256 px, 100 epochs; its test domains are DMC-GB's color_hard and video_easy with DMC-GB's own "
        f"colors and clips). {FLOOR_NOTE if floor['pooled'] is not None else ''}"
        f"This table: {scale_note}",
        "",
        "Per task:",
        "",
        "| task | policy | " + " | ".join(DOMAIN_NAMES.get(d, d) for d in domains) + " |",
        "|---|---|" + "---|" * len(domains),
    ]
    for task in tasks:
        for policy, by_domain in rows["per_task"][task].items():
            cells = " | ".join(fmt_interval(*by_domain[d]) for d in domains)
            lines.append(f"| {task} | {labels.get(policy, policy)} | {cells} |")
        lines += _floor_line(task, _floor_of(floor, task), len(domains))
    return "\n".join(lines)


def plot_robustness_bars(rows: dict[str, Any], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    domains, policies = rows["domains"], rows["policies"]
    width = 0.8 / len(policies)
    fig, ax = plt.subplots(figsize=(1.2 + 2.2 * len(domains), 3.2))
    for i, policy in enumerate(policies):
        x = np.arange(len(domains)) + (i - (len(policies) - 1) / 2) * width
        intervals = [rows["pooled"][policy][d]["interval"] or (math.nan,) * 3 for d in domains]
        means = [m for m, _, _ in intervals]
        err = np.array([[m - lo, hi - m] for m, lo, hi in intervals]).T
        ax.bar(x, means, width, yerr=None if np.isnan(err).all() else np.nan_to_num(err), capsize=3,
               label=policy)
        for xi, d in zip(x, domains, strict=True):
            paper = PAPER_TABLE3.get(d, {}).get(policy)
            if paper is not None:
                ax.plot([xi - width / 2, xi + width / 2], [paper, paper], "k--", lw=1)
    for j, d in enumerate(domains):
        paper = PAPER_TABLE3.get(d, {}).get("best pre-trained")
        if paper is not None:
            ax.plot([j - 0.4, j + 0.4], [paper, paper], ":", color="gray", lw=1)
    if rows["floor"]["pooled"] is not None:
        ax.axhline(rows["floor"]["pooled"], color="gray", ls="-.", lw=1, label=FLOOR_ROW)
    ax.set_xticks(range(len(domains)), [DOMAIN_NAMES.get(d, d) for d in domains], fontsize=8)
    ax.set_ylabel("normalized return x 100")
    ax.legend(fontsize=7)
    ax.grid(axis="y", alpha=0.3)
    ax.set_title("Mean and 95% CI over runs (tasks x seeds); dashed: the paper's Table 3; dotted: its best "
                 "pre-trained", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def write_robustness_report(studies: list[dict[str, Any]], out: Path, name: str, command: str,
                            scale_note: str, frames: dict[str, dict[str, np.ndarray]] | None = None,
                            seeds: list[int] | None = None) -> Path:
    """`out/<name>.md` (first line: the command) with `<name>_bars.png` and, given `frames` (task -> the
    output of `envs.factory.frames_in_domains` for `seeds`), `<name>_domains.png`."""
    from lfs_lerobot.viz.test_domains import save_test_domain_grid

    out.mkdir(parents=True, exist_ok=True)
    rows = robustness_rows(studies)
    tasks = [s["study"]["dataset"] for s in studies]
    bars = plot_robustness_bars(rows, out / f"{name}_bars.png")
    parts = [f"Produced by `{command}`", "",
             f"# {name}: the paper's Table 3 (visual robustness of BC policies) at a CPU scale", "",
             robustness_table(rows, tasks, scale_note), "", _wall_lines(studies), "",
             f"![table as bars]({bars.name})", ""]
    if frames:
        grid = save_test_domain_grid(frames, seeds or [], out / f"{name}_domains.png")
        parts += [f"![the test domains]({grid.name})", ""]
    path = out / f"{name}.md"
    path.write_text("\n".join(parts))
    (out / f"{name}.json").write_text(json.dumps(rows, indent=2, default=float))
    return path


def _study_labels(studies: list[dict[str, Any]]) -> list[str]:
    """Each study's row label: its task, with its scale where the task has several rows."""
    tasks = [s["study"]["dataset"] for s in studies]
    return [row_label({"task": task, "scale": scale_label(s["study"]) if tasks.count(task) > 1 else ""})
            for task, s in zip(tasks, studies, strict=True)]


def _wall_lines(studies: list[dict[str, Any]]) -> str:
    walls = [(label, study_wall_s(s)) for label, s in zip(_study_labels(studies), studies, strict=True)]
    each = "; ".join(f"{task}: {_hours(w)}" for task, w in walls)
    return (f"Total wall time of the runs (their recorded `wall_s`, dataset collection not included): "
            f"{_hours(sum(w for _, w in walls))} ({each}).")


SIMULATOR = ("mujoco", "dm_control")  # recorded by every run (gymnasium-robotics only by newer ones)


def _simulator_line(studies: list[dict[str, Any]]) -> str:
    """The simulator versions the runs were evaluated under, per row where the rows differ: pen on the
    same seeds moves with a MuJoCo release, so rows under different ones are not comparable seed by seed."""
    per_row = {}
    for label, study in zip(_study_labels(studies), studies, strict=True):
        found = set()
        for runs in study["results"].values():
            for run in runs:
                versions = (run.get("provenance") or {}).get("versions") or {}
                found.add(", ".join(f"{name} {versions[name]}" for name in SIMULATOR if versions.get(name)))
        per_row[label] = "; ".join(sorted(v or "unrecorded" for v in found)) or "unrecorded"
    if len(set(per_row.values())) == 1:
        return f"Simulator of every run: {next(iter(per_row.values()))}."
    each = "; ".join(f"{label}: {versions}" for label, versions in per_row.items())
    return ("Simulator versions differ between rows, so their figures on the same seeds are not comparable "
            f"one to one (docs/protocol.md, \"Reproducing a record\"): {each}.")


def _median_total_line(rows: list[dict[str, Any]]) -> str:
    """What the studies cost at each task's median run: a resumed run's `wall_s` counts its interrupted
    attempts, and a run beside another study runs slower, so the median is the figure to plan with."""
    parts, total = [], 0.0
    for row in rows:
        walls = _run_walls(row)
        if walls:
            parts.append(f"{row_label(row)}: {len(walls)} x {np.median(walls) / 60:.0f} min")
            total += len(walls) * float(np.median(walls))
    return f"At each task's median run: {_hours(total)} ({'; '.join(parts)})." if parts else ""


# ----------------------------------------------------------------------------- data efficiency


def data_efficiency_rows(studies: list[dict[str, Any]], max_return: float = 1000.0) -> dict[str, Any]:
    """Per policy and number of demonstrations the normalized values of every run, pooled over the studies
    (tasks) and per task, with means and intervals; and the tasks' floors."""
    counts = sorted({n for s in studies for n in s["study"]["demos"]})
    policies = list(dict.fromkeys(p for s in studies for p in s["study"]["policies"]))
    per_task = {}
    for study in studies:
        task = study["study"]["dataset"]
        per_task[task] = {p: {n: [] for n in counts} for p in study["results"]}
        for policy, runs in study["results"].items():
            for run in runs:
                per_task[task][policy][run["demos"]].append(normalized(run, "none", max_return))
    pooled = {p: {n: pool_tasks([by_policy.get(p, {}).get(n, []) for by_policy in per_task.values()])
                  for n in counts} for p in policies}
    return {"demos": counts, "policies": policies, "labels": policy_labels(studies),
            "pooled": {p: _intervals(v) for p, v in pooled.items()},
            "per_task": {t: {p: _intervals(v) for p, v in by_policy.items()}
                         for t, by_policy in per_task.items()},
            "floor": floors(studies, max_return)}


def _intervals(values: dict[Any, list[float]]) -> dict[Any, dict[str, Any]]:
    return {k: {"values": v, "interval": mean_interval(v) if v else None} for k, v in values.items()}


def data_efficiency_table(rows: dict[str, Any], scale_note: str) -> str:
    counts = rows["demos"]
    lines = ["| task | policy | " + " | ".join(f"{n} demos" for n in counts) + " |",
             "|---|---|" + "---|" * len(counts)]
    groups = [("all tasks", rows["pooled"]), *rows["per_task"].items()]
    floor, labels = rows["floor"], rows.get("labels", {})
    for task, by_policy in groups:
        for policy, by_count in by_policy.items():
            cells = [fmt_interval(*by_count[n]["interval"]) if by_count[n]["interval"] else "-"
                     for n in counts]
            lines.append(f"| {task} | {labels.get(policy, policy)} | " + " | ".join(cells) + " |")
        lines += _floor_line(task, _floor_of(floor, task), len(counts))
    lines += [
        "",
        "Normalized return x 100 (return / 1000) of each run's mean of its 3 best evaluations; mean over the "
        "runs (all tasks: tasks x seeds, shown once every task has as many finished runs; a task: its seeds) "
        f"with the {CONFIDENCE:.0%} confidence interval "
        "(Student's t, `scipy.stats.t`). Every run takes the same optimizer steps whatever its number of "
        "demonstrations (epochs scaled by max(demos) / N). The paper's Figure 7 (DMControl, 3 seeds) gives "
        "no figures in its text: more demonstrations help every method, and at 100 LfS leads while frozen "
        f"pre-trained representations do marginally better at 10. "
        f"{FLOOR_NOTE if floor['pooled'] is not None else ''}This table: {scale_note}",
    ]
    return "\n".join(lines)


def _floor_of(floor: dict[str, Any], task: str) -> float | None:
    """A report group's floor: "all tasks" is the tasks' mean."""
    return floor["pooled"] if task == "all tasks" else floor["per_task"].get(task)


def _floor_line(task: str, value: float | None, columns: int) -> list[str]:
    """A per-task table's floor row (the same value in every column), or none without a floor."""
    if value is None:
        return []
    return [f"| {task} | {FLOOR_ROW} | " + " | ".join([f"{value:.1f}"] * columns) + " |"]


def plot_data_efficiency(rows: dict[str, Any], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [("all tasks", rows["pooled"]), *rows["per_task"].items()]
    fig, axes = plt.subplots(1, len(groups), figsize=(3.6 * len(groups), 3.0), squeeze=False)
    for ax, (task, by_policy) in zip(axes[0], groups, strict=True):
        for k, (policy, by_count) in enumerate(by_policy.items()):
            counts = [n for n in rows["demos"] if by_count[n]["interval"]]
            mean, low, high = (np.array([by_count[n]["interval"][i] for n in counts]) for i in range(3))
            # error bars, not a band: a band is invisible at a count with no finished neighbour
            spread = None if np.isnan(low).all() else np.nan_to_num([mean - low, high - mean])
            dodge = 1.04 ** (k - (len(by_policy) - 1) / 2)  # policies side by side at one count (log axis)
            ax.errorbar(np.array(counts) * dodge, mean, yerr=spread, marker="o", capsize=3, label=policy)
        value = _floor_of(rows["floor"], task)
        if value is not None:
            ax.axhline(value, color="gray", ls="-.", lw=1, label=FLOOR_ROW)
        ax.set_xscale("log")
        ax.set_xticks(rows["demos"], [str(n) for n in rows["demos"]])
        ax.set_xlim(min(rows["demos"]) / 1.5, max(rows["demos"]) * 1.5)
        ax.set_xlabel("demonstrations")
        ax.set_ylabel("normalized return x 100")
        ax.set_title(task, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Mean and 95% CI over runs", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def write_data_efficiency_report(studies: list[dict[str, Any]], out: Path, name: str, command: str,
                                 scale_note: str) -> Path:
    """`out/<name>.md` (first line: the command) with `<name>_demos.png`."""
    out.mkdir(parents=True, exist_ok=True)
    rows = data_efficiency_rows(studies)
    plot = plot_data_efficiency(rows, out / f"{name}_demos.png")
    text = "\n".join([f"Produced by `{command}`", "",
                      f"# {name}: the paper's Figure 7 (data efficiency of BC policies) at a CPU scale", "",
                      data_efficiency_table(rows, scale_note), "", _wall_lines(studies), "",
                      f"![normalized return against demonstrations]({plot.name})", ""])
    path = out / f"{name}.md"
    path.write_text(text)
    (out / f"{name}.json").write_text(json.dumps(rows, indent=2, default=float))
    return path
