"""The training loss of every optimizer step, as `lerobot-train` computes it, kept beside the run.

LeRobot logs the loss averaged over `--log_freq` steps and keeps no record of it. With
`LFS_TRAIN_LOSS=<file>` (`lerobot train` sets `<run>/train_loss.jsonl`), the plugin wraps
`lerobot_train.update_policy` in the `lerobot-train` process and appends one line per step,
`{"step": s, "loss": v}`, where `v` is the loss value `update_policy` itself recorded
(`train_metrics.loss`, the main process's). A resumed run appends again from its checkpoint's step;
the last value written for a step is its value. The protocol stores, for each evaluated checkpoint,
the mean over the steps since the previous evaluation (`mean_between`).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

ENV = "LFS_TRAIN_LOSS"
FILE_NAME = "train_loss.jsonl"
TRAIN_MODULE = "lerobot.scripts.lerobot_train"


def enable(path: str) -> None:
    """Record every step's loss to `path` from the running `lerobot-train` (no-op elsewhere)."""
    script = sys.modules.get(TRAIN_MODULE)
    if script is None or getattr(script.update_policy, "__lfs_train_loss__", False):
        return
    update = script.update_policy
    main_process = os.environ.get("RANK", "0") == "0"

    def update_policy(train_metrics, *args, **kwargs):
        metrics, output = update(train_metrics, *args, **kwargs)
        if main_process:  # the tracker's step count is incremented after the update
            Path(path).parent.mkdir(parents=True, exist_ok=True)  # LeRobot makes the run folder later
            with open(path, "a") as log:
                log.write(json.dumps({"step": metrics.steps + 1, "loss": metrics.metrics["loss"].val}) + "\n")
        return metrics, output

    update_policy.__lfs_train_loss__ = True
    script.update_policy = update_policy


def read(run_dir: Path) -> dict[int, float]:
    """Step -> loss of a run's record (empty when the run has none: runs from before it existed)."""
    path = Path(run_dir) / FILE_NAME
    losses: dict[int, float] = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:  # a line cut short by a kill
                continue
            losses[int(row["step"])] = float(row["loss"])
    return losses


def mean_between(losses: dict[int, float], after: int, upto: int) -> float | None:
    """Mean loss of steps `after` < s <= `upto`; None when none of them was recorded."""
    values = [v for s, v in losses.items() if after < s <= upto]
    return sum(values) / len(values) if values else None
