"""`lerobot report studies=<preset>,<preset>,... [name=table2_cpu] [output_dir=docs/results]`."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

from lfs_lerobot.cli.args import Command
from lfs_lerobot.presets import PresetError, load_preset

COMMAND = Command(
    name="report",
    summary="Rebuild the Table 2 report (Markdown table with 95% confidence intervals, learning curves "
    "and a bar chart as PNG) from finished studies, without training: one task row per study.",
    keys={
        "studies": "comma-separated study presets, one per task row",
        "study_dirs": "comma-separated study folders, in the same order (default: runs/study-<preset>)",
        "name": "report name: <output_dir>/<name>.md, _curves.png, _bars.png (default: table2_cpu)",
        "output_dir": "where the report goes (default: docs/results)",
    },
    required=("studies",),
)


def run(values: dict[str, str], passthrough: list[str]) -> int:
    from lfs_lerobot.report import write_report

    names = [n for n in values["studies"].split(",") if n]
    dirs = [Path(d) for d in values["study_dirs"].split(",")] if "study_dirs" in values else \
        [Path(f"runs/study-{n}") for n in names]
    if len(dirs) != len(names):
        raise PresetError(f"study_dirs= names {len(dirs)} folders for {len(names)} studies; give one each.")
    studies, scales = [], []
    for name, folder in zip(names, dirs, strict=True):
        preset = load_preset("study", name)
        found = folder / "study.json"
        if not found.is_file():
            raise PresetError(f"No finished study at {folder} (no study.json); run "
                              f"`lerobot study study={name}` first (it resumes, reusing finished runs).")
        studies.append(json.loads(found.read_text()))
        scales.append(f"{name}: {preset.get('scale', preset['description'])}")
    command = shlex.join(["lerobot", "report", *(f"{k}={v}" for k, v in values.items())])
    path = write_report(studies, Path(values.get("output_dir", "docs/results")),
                        values.get("name", "table2_cpu"), command, "; ".join(scales) + ".")
    print(path.read_text(), file=sys.stdout)
    print(f"(written to {path})")
    return 0
