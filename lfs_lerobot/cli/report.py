"""`lerobot report studies=<preset>,<preset>,... [name=...] [output_dir=docs/results]`: the Table 2 report,
or Table 3's (studies with `eval_domains`) or the data-efficiency one (studies with `demos`).

It writes under runs/reports/ unless told otherwise (`output_dir=docs/results` rewrites the committed
report), and reads each study's records from runs/study-<preset>, or, where that does not exist, in place
from the committed docs/results/runs/study-<preset> (a fresh clone's)."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

from lfs_lerobot.cli.args import Command
from lfs_lerobot.cli.resolve import env_settings
from lfs_lerobot.presets import PresetError, load_preset

DEFAULT_OUTPUT_DIR = "runs/reports"

COMMAND = Command(
    name="report",
    summary="Rebuild a report from finished studies, without training (Markdown tables with 95% confidence "
    "intervals, PNG plots), one task per study: Table 2 (learning curves, bars); for robustness studies "
    "(eval_domains) Table 3 (clean / color_hard / video, bars, the test domains' frames); for "
    "data-efficiency studies (demos) normalized return against demonstrations (table, line plot).",
    keys={
        "studies": "comma-separated study presets of one kind, one per task (in Table 2's, a robustness "
                   "study stands for its task with its clean evaluations)",
        "study_dirs": "comma-separated study folders, in the same order (default: runs/study-<preset>, or "
                      "the committed docs/results/runs/study-<preset> where runs/ has none)",
        "name": "report name: <output_dir>/<name>.md and its PNGs (default: table2_cpu, table3_cpu or "
                "data_efficiency_cpu)",
        "output_dir": f"where the report goes (default: {DEFAULT_OUTPUT_DIR}; docs/results: the committed "
                      "report)",
    },
    required=("studies",),
)


DEFAULT_NAMES = {"table2": "table2_cpu", "robustness": "table3_cpu", "data_efficiency": "data_efficiency_cpu"}
FRAME_SEEDS = 3  # evaluation episodes shown per task in the test-domain grid


def run(values: dict[str, str], passthrough: list[str]) -> int:
    from lfs_lerobot import report
    from lfs_lerobot.cli.study import COMMITTED_RUNS, study_folder

    names = [n for n in values["studies"].split(",") if n]
    dirs = [Path(d) for d in values["study_dirs"].split(",")] if "study_dirs" in values else \
        [study_folder(n) for n in names]
    for folder in dirs:
        if "study_dirs" not in values and folder.parent == COMMITTED_RUNS:
            print(f"(runs/{folder.name} does not exist: reading the committed records in {folder})")
    if len(dirs) != len(names):
        raise PresetError(f"study_dirs= names {len(dirs)} folders for {len(names)} studies; give one each.")
    studies, scales = [], []
    for name, folder in zip(names, dirs, strict=True):
        preset = load_preset("study", name)
        found = folder / "study.json"
        if found.is_file():
            record = json.loads(found.read_text())
            check_record_of(name, preset, record, found)
        else:  # an unfinished study: the runs finished so far
            from lfs_lerobot.cli.study import finished_record

            record = finished_record(name, folder)
            if record is None:
                raise PresetError(f"No finished run of study {name} in {folder}; run `lerobot study "
                                  f"study={name}` first (it resumes, reusing finished runs).")
        studies.append(record)
        scale = f"{name}: {preset.get('scale', preset['description'])}"
        if record.get("overrides"):  # lerobot study's seeds= / epochs= / image_size= on the command line
            scale += " (overridden: " + ", ".join(
                f"{k}={','.join(map(str, v)) if isinstance(v, list) else v}"
                for k, v in record["overrides"].items()) + ")"
        if record.get("missing"):
            total = len(record["missing"]) + sum(len(runs) for runs in record["results"].values())
            scale += f" (unfinished: {total - len(record['missing'])} of {total} runs so far)"
        scales.append(scale)
    kinds = {report.study_kind(s) for s in studies}
    if kinds == {"table2", "robustness"}:  # a robustness study's clean runs are Table 2's protocol: its
        kinds = {"table2"}                 # lfs / lfs_aug make the task's row (finger spin's, today)
    if len(kinds) > 1:
        raise PresetError(f"studies= mixes kinds of study ({', '.join(sorted(kinds))}); one report each.")
    (kind,) = kinds
    if kind != "table2":  # normalized returns that may collapse: the floor to read them against
        from lfs_lerobot.cli.study import floor_on_eval_seeds

        for study, folder in zip(studies, dirs, strict=True):
            study["floor"] = floor_on_eval_seeds(study["study"], folder)
    command = shlex.join(["lerobot", "report", *(f"{k}={v}" for k, v in values.items())])
    out, name = Path(values.get("output_dir", DEFAULT_OUTPUT_DIR)), values.get("name", DEFAULT_NAMES[kind])
    note = "; ".join(scales) + "."
    if kind == "robustness":
        from lfs_lerobot.protocol import FIRST_EVAL_SEED  # deferred: LeRobot's evaluation loop and torch

        seeds = list(range(FIRST_EVAL_SEED, FIRST_EVAL_SEED + FRAME_SEEDS))
        path = report.write_robustness_report(studies, out, name, command, note,
                                              {s["study"]["dataset"]: domain_frames(s["study"], seeds)
                                               for s in studies}, seeds)
    elif kind == "data_efficiency":
        path = report.write_data_efficiency_report(studies, out, name, command, note)
    else:
        path = report.write_report(studies, out, name, command, note)
    print(path.read_text(), file=sys.stdout)
    print(f"(written to {path})")
    return 0


DESCRIPTIVE_KEYS = ("description", "scale")  # a study preset's prose: edited freely, shapes no run


def check_record_of(name: str, preset: dict, record: dict, path: Path) -> None:
    """A study.json is the record of study preset `name`: the settings it ran with (its `study`) are the
    preset's with the record's `overrides` (lerobot study's seeds= / epochs= / image_size=), the prose
    aside; one of another preset (or of this one before an edit) is refused."""
    from lfs_lerobot.cli.study import Overrides

    ran = record.get("study") if isinstance(record.get("study"), dict) else {}
    try:
        preset = Overrides.read(record.get("overrides")).apply(preset)
    except TypeError:  # not overrides of this project's
        raise PresetError(f"{path}: its overrides {record.get('overrides')!r} are not lerobot "
                          "study's.") from None
    for key in sorted((set(ran) | set(preset)) - set(DESCRIPTIVE_KEYS)):
        if ran.get(key) != preset.get(key):
            raise PresetError(
                f"{path} is not a record of study {name}: its {key} is {ran.get(key)!r}, the preset's is "
                f"{preset.get(key)!r}; pass that study's own folder in study_dirs= (or run `lerobot study "
                f"study={name}`).")


def domain_frames(study: dict, seeds: list[int]) -> dict:
    """The study's env (its dataset preset with the collection's image_size / render_quality) in each of
    its test domains, on `seeds`."""
    from lfs_lerobot.envs.factory import frames_in_domains

    collect = {k: str(v) for k, v in study.get("collect", {}).items()}
    env = env_settings(study["dataset"], collect)
    background = str(Path(study["background_dir"]).expanduser().resolve()) if "background_dir" in study \
        else None
    return frames_in_domains(env, list(study["eval_domains"]), seeds, background_dir=background)
