"""`python -m lfs_lerobot.analysis.own_seeds study_dir=<folder> [output=<report.md>] [device=cpu]`: every
finished run of a study evaluated again on its own seeds (`protocol.evaluate_on_own_seeds`, the PVR
pipeline's `base_seed=config.seed`), beside its figure on the fixed seeds; per policy the mean over
seeds with its 95% interval, and lfs_aug - lfs with Welch's. Resumable: a finished run's own_seeds.json
is read back, and an interrupted one goes on from its last evaluated checkpoint."""

from __future__ import annotations

import json
import re
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

from lfs_lerobot.evaluation import trained_env
from lfs_lerobot.plugin import register_all
from lfs_lerobot.presets import UserError
from lfs_lerobot.protocol import checkpoints, evaluate_on_own_seeds, own_first_seed
from lfs_lerobot.report import difference_interval, fmt_interval, mean_interval, metric_scale

RUN_NAME = re.compile(r"^(?P<policy>.+)-seed(?P<seed>\d+)$")


@dataclass(frozen=True)
class Settings:
    study_dir: Path
    output: Path | None = None
    device: str | None = None

    @classmethod
    def parse(cls, argv: list[str]) -> Settings:
        pairs = [a.split("=", 1) for a in argv]
        keys = ("study_dir", "output", "device")
        if any(len(p) != 2 for p in pairs) or not all(k in keys for k, _ in pairs):
            raise UserError("usage: python -m lfs_lerobot.analysis.own_seeds study_dir=<folder> "
                            "[output=<report.md>] [device=cpu]")
        values = dict(pairs)
        if "study_dir" not in values:
            raise UserError("study_dir= is required: a study's folder of runs, e.g. runs/study-pen_far_view.")
        study_dir = Path(values["study_dir"])
        if not study_dir.is_dir():
            raise UserError(f"study_dir={study_dir}: no such folder; give a study's folder of runs.")
        output = Path(values["output"]) if "output" in values else None
        return cls(study_dir, output, values.get("device"))


@dataclass(frozen=True)
class Run:
    folder: Path
    policy: str
    seed: int


def finished_runs(study_dir: Path) -> list[Run]:
    """The study's runs with a protocol.json and their checkpoints, by policy then seed."""
    runs = []
    for folder in sorted(study_dir.iterdir()):
        named = RUN_NAME.match(folder.name)
        if named and (folder / "protocol.json").is_file() and (folder / "checkpoints").is_dir():
            runs.append(Run(folder, named["policy"], int(named["seed"])))
    if not runs:
        raise UserError(f"study_dir={study_dir} holds no finished run with its checkpoints "
                        "(<policy>-seed<N>/protocol.json and checkpoints/).")
    return sorted(runs, key=lambda r: (r.policy, r.seed))


def cell(values: list[float], scale: float) -> str:
    return fmt_interval(*mean_interval([v * scale for v in values]))


def difference(treated: list[float], control: list[float], scale: float) -> str:
    return fmt_interval(*difference_interval([v * scale for v in treated], [v * scale for v in control]))


def write_report(settings: Settings, command: str, records: dict[str, list[tuple[Run, dict, dict]]]) -> str:
    metric = next(iter(records.values()))[0][1]["metric"]
    scale = metric_scale(metric)
    unit = "success %" if metric == "success" else metric
    lines = [f"Produced by `{command}`", "",
             f"# {settings.study_dir.name}: fixed evaluation seeds against each run's own", "",
             f"| policy | seeds | fixed seeds ({unit}) | own seeds ({unit}) | own - fixed "
             "| own seeds of each run |",
             "|---|---|---|---|---|---|"]
    for policy, rows in records.items():
        fixed = [clean["top_k_mean"] for _, clean, _ in rows]
        own = [mine["top_k_mean"] for _, _, mine in rows]
        starts = ", ".join(f"seed {run.seed}: {own_first_seed(run.seed)}.." for run, _, _ in rows)
        lines.append(f"| {policy} | {len(rows)} | {cell(fixed, scale)} | {cell(own, scale)} | "
                     f"{difference(own, fixed, scale)} | {starts} |")
    if {"lfs", "lfs_aug"} <= records.keys():
        lines += ["", "| lfs_aug - lfs | fixed seeds | own seeds |", "|---|---|---|"]
        by = {p: ([c["top_k_mean"] for _, c, _ in rows], [m["top_k_mean"] for _, _, m in rows])
              for p, rows in records.items()}
        lines.append(f"| {settings.study_dir.name} | {difference(by['lfs_aug'][0], by['lfs'][0], scale)} | "
                     f"{difference(by['lfs_aug'][1], by['lfs'][1], scale)} |")
    episodes = next(iter(records.values()))[0][2]["evaluations"][0]["episodes"]
    wall = sum(mine.get("wall_s", 0.0) for rows in records.values() for _, _, mine in rows)
    lines += ["", "Each cell: mean over seeds of each run's mean of its 3 best evaluations (every "
              f"checkpoint, {episodes} episodes each), with the 95% interval in brackets (Student's t "
              "over seeds; a difference: Welch's t). Fixed seeds: 1000.. for every run (protocol.json); "
              "own seeds: `protocol.own_first_seed(seed)`.. for the run trained with that seed "
              "(own_seeds.json), as the PVR pipeline evaluates each run from its own seed.",
              "", f"Evaluation time of the own seeds: {wall / 3600:.1f} h (their recorded `wall_s`)."]
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    register_all()  # the policy and env types the runs were trained with
    try:
        settings = Settings.parse(argv)
        runs = finished_runs(settings.study_dir)
    except UserError as error:
        print(error, file=sys.stderr)
        return 2
    records: dict[str, list[tuple[Run, dict, dict]]] = {}
    for number, run in enumerate(runs, 1):
        print(f"[{number}/{len(runs)}] {run.folder.name}: own seeds from {own_first_seed(run.seed)}",
              flush=True)
        mine = evaluate_on_own_seeds(run.folder, trained_env(checkpoints(run.folder)[-1]), run.seed,
                                     settings.device)
        clean = json.loads((run.folder / "protocol.json").read_text())
        records.setdefault(run.policy, []).append((run, clean, mine))
    command = "python -m lfs_lerobot.analysis.own_seeds " + " ".join(shlex.quote(a) for a in argv)
    report = write_report(settings, command, records)
    print(report)
    if settings.output is not None:
        try:
            settings.output.parent.mkdir(parents=True, exist_ok=True)
            settings.output.write_text(report)
        except OSError as error:
            print(f"output={settings.output}: cannot be written ({error.strerror}); the records are kept in "
                  "each run's own_seeds.json: give another output=.", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
