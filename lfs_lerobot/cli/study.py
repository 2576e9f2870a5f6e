"""`lerobot study study=<preset> [output_dir=DIR] [seeds=1,2 epochs=N image_size=N precision=P device=D]
[launcher=local|local_jobs|slurm ...]`: policies x seeds on one dataset, as a table.

Collects the dataset (if needed), trains every policy with every seed through `lerobot train`
(protocol=paper: the mean of the 3 best evaluations), and writes `study.json` and `study.md`.
Re-running it skips finished runs and continues interrupted ones from their last checkpoint.

Two optional preset keys widen a study:
- `eval_domains: [none, color_hard, video]` (and `background_dir:` for video): each run's 3 selected
  checkpoints (its top 3 on the clean evaluation) are evaluated again, on the same seeds, in each test
  domain (`protocol.evaluate_in_domain`); the selection never sees a test domain.
- `demos: [10, 25, 100]`: every policy and seed is trained on a dataset of that many demonstrations
  (collected as `<root>-<N>demos`: episode i has seed i, so smaller sets are the first episodes of
  larger ones). `epochs` and `eval_every_epochs` are scaled by max(demos) / N, so every run takes the
  same optimizer steps and is evaluated at the same points: only the amount of data changes.

`reuse_runs_from: <other study>` takes the finished runs the two studies share from the other study's
records (runs/study-<other>, else the committed docs/results/runs/study-<other>) instead of training
them again: the same dataset preset, collection and training keys (checked), the runs of the same
policy and seed; for a study with `demos:`, the runs on the other study's number of demonstrations.
Each run's `protocol.json` (and the `domain_*.json` the other study has) is copied into this study's
folder, with `reused.json` naming where from, and the other study's `oracle.json` and `floor.json`
too; a test domain the other study did not evaluate is evaluated on its checkpoints (linked, not
copied) when it has them, else the run is trained here.

While it runs, one line per run: `run 3/6 lfs_aug seed 2: started`, `... finished in 14.2 min, top-3
mean 589.5; about 45 min left` (the mean time of the runs finished in this invocation, times the runs
left; before one has finished, the mean of the study's runs finished earlier on a machine like this
one (their records' `machine`), else `lerobot train`'s estimate), `run 1/6 lfs seed 1: reused (finished
earlier)`.

The scale on the command line (`Overrides`, parsed once here): `seeds=` replaces the preset's seeds,
`policies=` its policies entries (`policies=lfs_aug,timm:resnet18`: a benchmarked encoder beside LfS),
`epochs=` its `train: epochs`, `image_size=` its `collect:` / `record:` image size (so another dataset
variant), `precision=` its `train: precision` (fp32 on a CPU without bf16 instructions, where a bf16
preset is emulated and slow), `device=` where the runs train and evaluate. A study with a scale override
writes to its own folder by default, `runs/study-<preset>-epochs<N>-image_size<N>-<precision>` (seeds,
policies and device do not change a run, so they keep the folder: seeds=1,2 now and seeds=1,2,3,4,5
later train 3 more runs; policies=timm:resnet18 adds that encoder's runs beside the preset's); and every
run records the settings it was trained with (`settings` in its protocol.json, and in its attempts file
while it trains), so a folder's finished or interrupted run of other settings is refused, never reused
(records from before `settings` existed are checked on their last evaluation's epoch). The overrides
are written to `<study>/overrides.json` and into study.json, so `lerobot report` reads them back.

Where the runs train: lfs_lerobot/cli/launch.py (`launcher=local`, one after another, the default;
`local_jobs` and `slurm`: a submitit job per run).
"""

from __future__ import annotations

import copy
import json
import shlex
import shutil
import statistics
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from lfs_lerobot.cli import collect, launch, record, train
from lfs_lerobot.cli.args import BOOLEAN, PRECISIONS, WRITABLE_FOLDER, Command, Value, integer, one_of
from lfs_lerobot.cli.entries import check_entries, entry_args, folder_of
from lfs_lerobot.cli.resolve import ENV_OVERRIDES, default_root, env_settings, resolve_dataset
from lfs_lerobot.estimate import duration
from lfs_lerobot.presets import PresetError, UserError, load_preset, precision_of
from lfs_lerobot.protocol import FIRST_EVAL_SEED, TOP_K, ProtocolConfig, evaluate_in_domain
from lfs_lerobot.provenance import dataset_record, machine, versions
from lfs_lerobot.report import metric_scale

COMMAND = Command(
    name="study",
    summary="Train several policy presets with several seeds on one dataset preset and tabulate the "
    "paper's metric (mean of the 3 best evaluations), mean and spread over seeds; a preset's "
    "eval_domains: also evaluates those 3 checkpoints in DMControl test domains, its demos: trains on "
    "that many demonstrations each.",
    keys={
        "study": "study preset",
        "output_dir": "study folder (default: runs/study-<preset>)",
        "root": "dataset folder (default: $HF_LEROBOT_HOME/lfs/<dataset>[-overrides])",
        "device": "cpu, cuda or mps",
        "seeds": "comma-separated training seeds, instead of the preset's (e.g. seeds=1,2)",
        "policies": "comma-separated policies entries, instead of the preset's: policy presets or encoders "
                    "(e.g. policies=lfs_aug,timm:resnet18; an entry's own keys after a space, quoted); runs "
                    "keep the study's folder",
        "epochs": "epochs of every run, instead of the preset's train: epochs (its own output folder)",
        "image_size": "frame side in pixels of the study's dataset, instead of the preset's collect: / "
                      "record: image_size (another dataset; its own output folder)",
        "precision": "fp32 or bf16 for every run, instead of the preset's train: precision (its own output "
                     "folder)",
        "launcher": "local (one run after another here, the default), local_jobs (a submitit job per run "
                    "on this machine) or slurm (a SLURM job per run through submitit)",
        "max_jobs": "jobs at once (local_jobs: default 2; slurm: the array's parallelism)",
        "wait": "slurm: true (default) waits for the jobs and writes study.json; false returns once they "
                "are submitted",
        "slurm_partition": "SLURM partition",
        "slurm_gpus_per_node": "GPUs per job (with device=cuda)",
        "slurm_cpus_per_task": "CPU cores per job",
        "slurm_time_min": f"wall-time limit of a job in minutes (default {launch.DEFAULT_TIME_MIN}; also "
                          "local_jobs')",
    },
    required=("study",),
    epilog="A run never trains twice: finished runs are reused, a run whose lock (<run>.lock) is held or "
           "whose job (<run>.job.json) is queued or running is skipped; `lerobot report "
           "studies=<preset> study_dirs=<output_dir>` reads the runs finished so far.",
    values={"root": WRITABLE_FOLDER,  # its datasets are collected there (and beside it, per demo count)
            "seeds": Value("comma-separated distinct whole numbers >= 0", lambda text: _seeds(text)),
            "policies": Value("comma-separated policy presets or encoders (lfs_aug,timm:resnet18)",
                              lambda text: check_entries(None, _policies(text))),
            "precision": one_of(*PRECISIONS),
            "launcher": one_of(*launch.LAUNCHERS), "max_jobs": integer(1), "wait": BOOLEAN,
            "slurm_partition": Value("a SLURM partition name", lambda text: _partition(text)),
            "slurm_gpus_per_node": integer(0), "slurm_cpus_per_task": integer(1),
            "slurm_time_min": integer(1)},
)


# Committed study records (protocol.json, domain_*.json, oracle.json, floor.json; no weights).
COMMITTED_RUNS = Path("docs/results/runs")
REUSED = "reused.json"  # in a run folder whose records were copied from another study's


def study_folder(name: str) -> Path:
    """Where study `name`'s records are read: runs/study-<name> when it exists, else the committed
    docs/results/runs/study-<name> when that does."""
    local, committed = Path(f"runs/study-{name}"), COMMITTED_RUNS / f"study-{name}"
    return committed if not local.exists() and committed.exists() else local


def _seeds(text: str) -> list[int]:
    items = text.split(",")
    seeds = [int(item) for item in items]  # ValueError: not a whole number
    if any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise ValueError
    return seeds


def _policies(text: str) -> list[str]:
    entries = [item.strip() for item in text.split(",")]
    if not all(entries):
        raise ValueError
    return entries


def _partition(text: str) -> None:
    if not text or any(c.isspace() or c in ",=" for c in text):
        raise ValueError


@dataclass(frozen=True)
class Overrides:
    """The study's scale on the command line: `seeds=`, `epochs=`, `image_size=`, `precision=`, and
    `policies=` (the entries to run instead of the preset's, e.g. `policies=lfs_aug,timm:resnet18`);
    device= stays a value of the runs, not of the study."""

    seeds: list[int] | None = None
    epochs: int | None = None
    image_size: int | None = None
    policies: list[str] | None = None
    precision: str | None = None

    @classmethod
    def of(cls, values: dict[str, str]) -> Overrides:
        return cls(seeds=_seeds(values["seeds"]) if "seeds" in values else None,
                   epochs=int(values["epochs"]) if "epochs" in values else None,
                   image_size=int(values["image_size"]) if "image_size" in values else None,
                   policies=_policies(values["policies"]) if "policies" in values else None,
                   precision=values.get("precision"))

    @classmethod
    def read(cls, record: dict[str, Any] | None) -> Overrides:
        return cls(**(record or {}))

    def record(self) -> dict[str, Any]:
        return {k: v for k, v in (("seeds", self.seeds), ("epochs", self.epochs),
                                  ("image_size", self.image_size), ("policies", self.policies),
                                  ("precision", self.precision))
                if v is not None}

    def apply(self, study: dict) -> dict:
        """The preset with these overrides: what the study runs."""
        study = copy.deepcopy(study)
        if self.seeds is not None:
            study["seeds"] = list(self.seeds)
        if self.policies is not None:
            study["policies"] = list(self.policies)
        if self.epochs is not None:
            study["train"] = {**study.get("train", {}), "epochs": self.epochs}
        if self.precision is not None and self.precision != precision_of(study):  # the default stays unset
            study["train"] = {**study.get("train", {}), "precision": self.precision}
        if self.image_size is not None:
            section = "record" if "record" in study else "collect"
            study[section] = {**study.get(section, {}), "image_size": self.image_size}
        return study

    def folder_suffix(self, preset: dict) -> str:
        """What names an output folder of another scale than the preset's: the overrides that change
        what a run is (not seeds), where they differ from the preset."""
        section = preset.get("record") or preset.get("collect") or {}
        suffix = ""
        if self.epochs is not None and self.epochs != preset.get("train", {}).get("epochs"):
            suffix += f"-epochs{self.epochs}"
        if self.image_size is not None and self.image_size != section.get("image_size"):
            suffix += f"-image_size{self.image_size}"
        if self.precision is not None and self.precision != precision_of(preset):
            suffix += f"-{self.precision}"
        return suffix


OVERRIDES_FILE = "overrides.json"


def default_output_dir(name: str, preset: dict, overrides: Overrides) -> Path:
    return Path(f"runs/study-{name}{overrides.folder_suffix(preset)}")


def overrides_in(output_dir: Path | None) -> Overrides:
    """The overrides `output_dir` was run with (none where it has no overrides.json)."""
    file = output_dir / OVERRIDES_FILE if output_dir is not None else None
    return Overrides.read(json.loads(file.read_text())) if file and file.is_file() else Overrides()


def study_of(name: str, output_dir: Path | None = None, overrides: Overrides | None = None) -> dict:
    """Study preset `name` with its overrides: those given, else the ones `output_dir` was run with."""
    if overrides is None:
        overrides = overrides_in(output_dir)
    return overrides.apply(load_preset("study", name))


def _strings(section: dict) -> dict[str, str]:
    return {k: str(v).lower() if isinstance(v, bool) else str(v) for k, v in section.items()}


def run_label(policy: str, run: dict) -> str:
    return f"{policy}, {run['demos']} demos" if "demos" in run else policy


def table(study: dict, results: dict[str, list[dict]]) -> str:
    rows: dict[str, list[dict]] = {}
    for policy, runs in results.items():
        for run in runs:
            rows.setdefault(run_label(policy, run), []).append(run)
    domains = [d for d in study.get("eval_domains", []) if d != "none"]
    lines = [f"# {study['description']}", "", "| policy | " + " | ".join(f"seed {s}" for s in study["seeds"])
             + " | mean | std |" + "".join(f" {d}: mean |" for d in domains),
             "|---" * (len(study["seeds"]) + 3 + len(domains)) + "|"]
    metric = next(iter(results.values()))[0]["metric"]
    scale = metric_scale(metric)  # success rates in percent, as in the report
    for label, runs in rows.items():
        values = [scale * r["top_k_mean"] for r in runs]
        spread = statistics.stdev(values) if len(values) > 1 else 0.0
        cells = [f"{scale * statistics.mean(r['domains'][d]['top_k_mean'] for r in runs):.1f}"
                 for d in domains]
        lines.append(f"| {label} | " + " | ".join(f"{v:.1f}" for v in values)
                     + f" | {statistics.mean(values):.1f} | {spread:.1f} |"
                     + "".join(f" {c} |" for c in cells))
    unit = " (%)" if scale != 1 else ""
    lines += ["", f"Metric: {metric}{unit}, mean of the {TOP_K} best evaluations of each run"
              + (f"; in {', '.join(domains)}: the same {TOP_K} checkpoints, same seeds." if domains else ".")]
    return "\n".join(lines)


def check_study(name: str, study: dict, overrides: Overrides | None = None) -> None:
    """The preset's keys and values (with the command line's `overrides`, already applied to `study`),
    before anything is collected or trained."""
    for key in ("description", "dataset", "policies", "seeds"):
        if key not in study:
            raise PresetError(f"Study preset '{name}' has no `{key}:`.")
    load_preset("dataset", study["dataset"])
    check_entries(name, study["policies"])  # presets, or encoders (timm:resnet18), with their own keys
    if not study["seeds"] or not all(isinstance(s, int) and s >= 0 for s in study["seeds"]):
        raise PresetError(f"Study preset '{name}': seeds must be whole numbers >= 0, got {study['seeds']}.")
    from lfs_lerobot.envs.distraction import DISTRACTIONS, background_problem

    domains = study.get("eval_domains", ["none"])
    unknown = [d for d in domains if d not in DISTRACTIONS]
    if unknown or len(set(domains)) != len(domains):
        raise PresetError(f"Study preset '{name}': eval_domains {domains}: each once, from "
                          f"{', '.join(DISTRACTIONS)}.")
    env_type = load_preset("dataset", study["dataset"])["env"]["type"]
    if any(d != "none" for d in domains) and env_type != "lfs_dmc":
        raise PresetError(f"Study preset '{name}': eval_domains are DMControl test domains; dataset "
                          f"{study['dataset']} is {env_type}.")
    if "background_dir" in study:
        problem = background_problem(str(study["background_dir"]))
        if problem is None and "video" not in domains:
            problem = "it sets the frames of the video domain, and eval_domains has no video"
        if problem:
            raise PresetError(f"Study preset '{name}': background_dir={study['background_dir']}: {problem}.")
    demos = study.get("demos")
    if demos is not None and (not demos or not all(isinstance(n, int) and n >= 1 for n in demos)
                              or len(set(demos)) != len(demos)):
        raise PresetError(f"Study preset '{name}': demos {demos}: distinct whole numbers >= 1.")
    if "reuse_runs_from" in study:
        check_reuse_runs_from(name, study, overrides)


def collected_episodes(study: dict) -> int:
    """The demonstrations of a study without `demos:` (its collect or record keys, else its dataset's)."""
    default = load_preset("dataset", study["dataset"]).get("collect", {}).get("episodes", 100)
    return int((study.get("collect") or study.get("record") or {}).get("episodes", default))


def run_train_keys(study: dict, demos: int | None) -> dict[str, str]:
    """The `train:` keys of the study's runs on `demos` demonstrations, epochs filled in."""
    keys = _strings(study.get("train", {}))
    return demos_schedule(keys, 1, 1) if demos is None else demos_schedule(keys, demos, max(study["demos"]))


def other_study(study: dict, overrides: Overrides | None = None) -> dict:
    """The study `reuse_runs_from` names, at this study's scale: the command line's epochs= and image_size=
    apply to both (seeds= does not: it changes no run)."""
    other = load_preset("study", str(study["reuse_runs_from"]))
    return other if overrides is None else replace(overrides, seeds=None).apply(other)


def check_reuse_runs_from(name: str, study: dict, overrides: Overrides | None = None) -> None:
    """`reuse_runs_from:` names a study whose runs are this study's: the same data, the same training."""
    source = str(study["reuse_runs_from"])
    where = f"Study preset '{name}': reuse_runs_from: {source}"
    if source == name:
        raise PresetError(f"{where}: a study cannot reuse its own runs.")
    other = other_study(study, overrides)
    if "demos" in other:
        raise PresetError(f"{where} has demos:; reuse the runs of a study without demos.")
    if other["dataset"] != study["dataset"]:
        raise PresetError(f"{where} trains on {other['dataset']}, this study on {study['dataset']}.")
    for key in ("collect", "record"):
        ours = {k: v for k, v in (study.get(key) or {}).items() if k != "episodes"}
        theirs = {k: v for k, v in (other.get(key) or {}).items() if k != "episodes"}
        if ours != theirs:
            raise PresetError(f"{where} has {key}: {theirs}, this study {ours} (episodes aside).")
    if "eval_domains" in other and study.get("background_dir") != other.get("background_dir"):
        raise PresetError(f"{where} evaluates its test domains with background_dir: "
                          f"{other.get('background_dir')}, this study with {study.get('background_dir')}.")
    episodes = collected_episodes(other)
    if "demos" in study and episodes not in study["demos"]:
        raise PresetError(f"{where} trains on {episodes} demonstrations, not one of demos {study['demos']}.")
    if "demos" not in study and episodes != collected_episodes(study):
        raise PresetError(f"{where} trains on {episodes} demonstrations, this study on "
                          f"{collected_episodes(study)}.")
    demos = episodes if "demos" in study else None
    if run_train_keys(study, demos) != run_train_keys(other, None):
        raise PresetError(f"{where} trains with {run_train_keys(other, None)}; this study's runs on "
                          f"{episodes} demonstrations with {run_train_keys(study, demos)}.")


def _source_folders(study: dict, output_dir: Path, overrides: Overrides | None = None) -> list[Path]:
    """Where the records of `reuse_runs_from` may be: beside this study's folder, under runs/, committed
    (the committed ones at the preset's scale only); at another scale, the folder that scale names."""
    name = str(study["reuse_runs_from"])
    suffix = overrides.folder_suffix(load_preset("study", name)) if overrides is not None else ""
    folder = f"study-{name}{suffix}"
    found: list[Path] = []
    for candidate in (output_dir.parent / folder, Path("runs") / folder,
                      *([COMMITTED_RUNS / folder] if not suffix else [])):
        if candidate.is_dir() and not any(candidate.resolve() == f.resolve() for f in found):
            found.append(candidate)
    return found


def reuse_source(study: dict, output_dir: Path, policy: str, seed: int, demos: int | None,
                 overrides: Overrides | None = None) -> Path | None:
    """The other study's finished run that is this one (`reuse_runs_from`), or None. Its seeds are not
    checked: a folder may hold more than its preset's (seeds= on the command line)."""
    if "reuse_runs_from" not in study:
        return None
    other = other_study(study, overrides)
    if policy not in other["policies"]:
        return None
    if demos is not None and demos != collected_episodes(other):
        return None
    for folder in _source_folders(study, output_dir, overrides):
        if (folder / run_name(folder_of(policy), seed) / "protocol.json").is_file():
            return folder / run_name(folder_of(policy), seed)
    return None


def can_reuse(source: Path | None, run_dir: Path, domains: list[str]) -> bool:
    """Whether the other study's run `source` can stand for `run_dir`: this study has not started the run
    itself, and each test domain is evaluated there or can be (its checkpoints are there)."""
    if source is None or run_dir.exists():
        return False
    evaluated = all((source / f"domain_{d}.json").is_file() for d in domains)
    return evaluated or (source / "checkpoints").is_dir()


def reuse_run(source: Path, run_dir: Path, domains: list[str]) -> None:
    """Copies the finished run's records into `run_dir` (`can_reuse`); a test domain it was not evaluated
    in is evaluated here on its checkpoints, linked."""
    unevaluated = [d for d in domains if not (source / f"domain_{d}.json").is_file()]
    run_dir.mkdir(parents=True)
    for found in [source / "protocol.json", *(source / f"domain_{d}.json" for d in domains)]:
        if found.is_file():
            shutil.copy2(found, run_dir / found.name)
    if unevaluated:  # evaluated here, on the other study's checkpoints (read only)
        (run_dir / "checkpoints").symlink_to((source / "checkpoints").resolve(), target_is_directory=True)
    (run_dir / REUSED).write_text(json.dumps({"from": str(source)}, indent=2))


def reuse_caches(study: dict, output_dir: Path, overrides: Overrides | None = None) -> None:
    """The other study's oracle.json and floor.json (the same env and evaluation seeds), where this
    study has none."""
    for name in ("oracle.json", "floor.json"):
        for folder in _source_folders(study, output_dir, overrides):
            if (folder / name).is_file() and not (output_dir / name).exists():
                output_dir.mkdir(parents=True, exist_ok=True)
                shutil.copy2(folder / name, output_dir / name)


def demos_schedule(train: dict[str, str], demos: int, most: int) -> dict[str, str]:
    """The `train:` keys for a run on `demos` of `most` demonstrations: epochs and the evaluation interval
    scaled by most / demos, so that every demonstration count gets the same steps and evaluation points."""
    scale = most / demos
    epochs = int(train.get("epochs", ProtocolConfig.epochs))
    every = int(train.get("eval_every_epochs", ProtocolConfig.eval_every_epochs))
    return {**train, "epochs": str(round(epochs * scale)), "eval_every_epochs": str(round(every * scale))}


def demos_root(base: Path, demos: int) -> Path:
    return base.with_name(f"{base.name}-{demos}demos")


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
    `oracle.json`): for data the twin's scripted demonstrator recorded, that demonstrator without its
    noise; None for data without a simulated oracle (teleoperated on the arm)."""
    cached = output_dir / "oracle.json"
    episodes = eval_episodes(study)
    if (figure := _read_cache(cached, episodes)) is not None:
        return figure
    from lfs_lerobot.cli.resolve import resolve_dataset
    from lfs_lerobot.oracles.factory import make_oracle

    preset = load_preset("dataset", study["dataset"])
    if "oracle" not in preset:  # recorded data: the twin's scripted demonstrator, else (the arm) none
        if preset["env"].get("type") != "lfs_xarm_sim" or study.get("record", {}).get("teleop") != "scripted":
            return None
        from lfs_lerobot.robot.sim.expert import unperturbed_actor

        act, reset = unperturbed_actor()
        env = env_settings(study["dataset"], selection)  # what the runs are evaluated in: no dataset needed
        figure = {**_on_eval_seeds(act, env, episodes, reset), "actor": "scripted, noise 0"}
        _write_cache(cached, figure)
        return figure
    dataset = resolve_dataset(selection)
    if not dataset.metadata.get("env"):
        return None
    oracle = make_oracle(preset["oracle"])
    figure = _on_eval_seeds(oracle.act, dataset.metadata["env"], episodes, oracle.reset)
    _write_cache(cached, figure)
    return figure


def floor_on_eval_seeds(study: dict, output_dir: Path) -> dict[str, Any]:
    """All-zero actions on the runs' evaluation seeds, in the study's env on the true state: the task's
    floor, what a policy that ignores its images scores (cached in `floor.json`)."""
    cached = output_dir / "floor.json"
    episodes = eval_episodes(study)
    if (figure := _read_cache(cached, episodes)) is not None:
        return figure
    from lfs_lerobot.analysis.learnability import blind_actor

    env = load_preset("dataset", study["dataset"])["env"]  # the physics: image settings do not matter
    figure = {**_on_eval_seeds(blind_actor("zero"), env, episodes), "actor": "zero"}
    _write_cache(cached, figure)
    return figure


def _read_cache(path: Path, episodes: int) -> dict[str, Any] | None:
    """A cached figure, if it was measured on the runs' evaluation seeds now (the same first seed and
    episode count): a study preset whose `eval_episodes` changed gets a new figure, not the old one."""
    if not path.is_file():
        return None
    figure = json.loads(path.read_text())
    same = figure.get("episodes") == episodes and figure.get("first_seed") == FIRST_EVAL_SEED
    return figure if same else None


def _write_cache(path: Path, figure: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(figure, indent=2))


def eval_episodes(study: dict) -> int:
    """The episodes of each of the study's evaluations (its `train:` key, else its dataset preset's)."""
    default = load_preset("dataset", study["dataset"]).get("eval", {}).get("episodes", 10)
    return int(study.get("train", {}).get("eval_episodes", default))


def _on_eval_seeds(act, env: dict, episodes: int, reset=None) -> dict[str, Any]:
    from lfs_lerobot.analysis.learnability import true_state_episodes

    returns, successes = true_state_episodes(act, env, episodes, reset=reset)
    return {"return": sum(returns) / episodes, "success": sum(successes) / episodes, "episodes": episodes,
            "first_seed": FIRST_EVAL_SEED, "returns": returns}


def data_keys(study: dict, values: dict[str, str]) -> dict[str, str]:
    """The keys of `lerobot collect` / `lerobot record` that make the study's (largest) dataset."""
    base = {"dataset": study["dataset"], **_strings(study.get("record") or study.get("collect", {}))}
    if "root" in values:
        base["root"] = values["root"]
    return base


def selection_of(data: dict[str, str]) -> dict[str, str]:
    """The keys that find a collected dataset again (`resolve_dataset`)."""
    return {k: v for k, v in data.items() if k in ("dataset", "root", *ENV_OVERRIDES)}


def run_name(policy: str, seed: int, demos: int | None = None) -> str:
    return f"{policy}-seed{seed}" if demos is None else f"{policy}-{demos}demos-seed{seed}"


def datasets_of(study: dict, values: dict[str, str]) -> dict[int | None, dict[str, str]]:
    """The keys of each of the study's datasets (one per demonstration count), by count (None: one)."""
    base = data_keys(study, values)
    data: dict[int | None, dict[str, str]] = {}
    for demos in study.get("demos") or [None]:
        data[demos] = dict(base)
        if demos is not None:
            root = Path(values["root"]) if "root" in values else default_root(study["dataset"], base)
            data[demos].update(episodes=str(demos), root=str(demos_root(root, demos)))
    return data


def largest(data: dict[int | None, dict[str, str]]) -> dict[str, str]:
    """The selection of the study's largest dataset (its oracle and provenance)."""
    return selection_of(data[max(data)] if None not in data else data[None])


@dataclass(frozen=True)
class RunSpec:
    """One run of a study, everything a job needs (no preset is read again there): `lerobot train`'s
    keys, the device, and the test domains to evaluate its selected checkpoints in (with the env)."""

    run_dir: Path
    args: dict[str, str]
    policy: str
    seed: int
    demos: int | None = None
    device: str | None = None
    passthrough: tuple[str, ...] = ()
    domains: tuple[str, ...] = ()
    env: dict[str, Any] | None = field(default=None, compare=False)
    background_dir: str | None = None
    max_return: float | None = None


def plan_runs(study: dict, output_dir: Path, data: dict[int | None, dict[str, str]],
              values: dict[str, str], passthrough: list[str]) -> list[RunSpec]:
    """The study's runs, seed-major (a partly finished study already compares the policies)."""
    counts = study.get("demos") or [None]
    domains = tuple(d for d in study.get("eval_domains", ["none"]) if d != "none")
    background_dir = str(Path(study["background_dir"]).expanduser().resolve()) \
        if "background_dir" in study else None
    max_return = load_preset("dataset", study["dataset"]).get("eval", {}).get("max_return")
    train_keys = _strings(study.get("train", {}))
    specs = []
    for seed in study["seeds"]:
        for demos in counts:
            selection = selection_of(data[demos])
            train_args = train_keys if demos is None else demos_schedule(train_keys, demos, max(counts))
            for policy in study["policies"]:
                specs.append(RunSpec(
                    run_dir=output_dir / run_name(folder_of(policy), seed, demos),
                    args={**selection, **entry_args(policy, train_args), "seed": str(seed)},
                    policy=policy, seed=seed, demos=demos, device=values.get("device"),
                    passthrough=tuple(passthrough), domains=domains, background_dir=background_dir,
                    max_return=max_return))
    return specs


def record_of(spec: RunSpec) -> dict | None:
    """The run's record in study.json (its protocol.json, seed, demos, test domains), None if unfinished."""
    found = [spec.run_dir / "protocol.json", *(spec.run_dir / f"domain_{d}.json" for d in spec.domains)]
    if not all(f.is_file() for f in found):
        return None
    run = {**json.loads(found[0].read_text()), "seed": spec.seed}
    if spec.demos is not None:
        run["demos"] = spec.demos
    if spec.domains:
        run["domains"] = {d: json.loads(f.read_text()) for d, f in zip(spec.domains, found[1:], strict=True)}
    return run


def results_of(study: dict, specs: list[RunSpec], sources: dict[Path, Path | None] | None = None
               ) -> tuple[dict[str, list[dict]], list[str]]:
    """The finished runs' records by policy (the study's order), and the names of the others. `sources`:
    the `reuse_runs_from` run of each run folder, read in place where the run folder has no record."""
    results: dict[str, list[dict]] = {}
    missing = []
    for spec in specs:
        run = record_of(spec)
        source = (sources or {}).get(spec.run_dir)
        if run is None and source is not None and not spec.run_dir.exists():  # not copied yet
            run = record_of(replace(spec, run_dir=source))
        if run is None:
            missing.append(spec.run_dir.name)
        else:
            results.setdefault(spec.policy, []).append(run)
    return {policy: results[policy] for policy in study["policies"] if policy in results}, missing


def finished_record(name: str, output_dir: Path, values: dict[str, str] | None = None) -> dict | None:
    """What study.json will hold (without its provenance), for the runs finished so far in `output_dir`
    (none trained here), in the study's order, with the overrides that folder was run with; None when
    none has. `missing`: the runs still to run."""
    study = study_of(name, output_dir)
    overrides = overrides_in(output_dir)
    data = datasets_of(study, values or {})
    specs = plan_runs(study, output_dir, data, values or {}, [])
    sources = {spec.run_dir: reuse_source(study, output_dir, spec.policy, spec.seed, spec.demos, overrides)
               for spec in specs}
    results, missing = results_of(study, specs, sources)
    if not results:
        return None
    record = {"study": study, "results": results, "missing": missing,
              "oracle": oracle_on_eval_seeds(study, largest(data), output_dir)}
    overrides = output_dir / OVERRIDES_FILE
    if overrides.is_file():
        record["overrides"] = json.loads(overrides.read_text())
    return record


# The keys of a run that do not change what it learns (where and how fast it runs): left out of the
# settings a finished run is compared on.
NOT_SETTINGS = ("root", "output_dir", "resume", "device", "num_workers", "frame_cache")


def run_settings(args: dict[str, str]) -> dict[str, str]:
    return {k: v for k, v in sorted(args.items()) if k not in NOT_SETTINGS}


def settings_conflict(run_dir: Path, args: dict[str, str]) -> str | None:
    """How the run in `run_dir` (finished, or interrupted with its attempts file) was trained otherwise
    than `args` asks, or None. A record without `settings` (from before they were recorded) is checked
    on its epochs: its last evaluation falls at the epochs, rounded up to whole evaluation intervals."""
    for path in (run_dir / "protocol.json", _attempts(run_dir)):
        if path.is_file():
            recorded = json.loads(path.read_text())
            break
    else:
        return None
    wanted = run_settings(args)
    if "settings" in recorded:
        had = recorded["settings"]
        differ = [k for k in sorted(set(had) | set(wanted)) if had.get(k) != wanted.get(k)]
        return ", ".join(f"{k}={had.get(k, '(unset)')} (now {wanted.get(k, '(unset)')})" for k in differ) \
            or None
    evaluations = recorded.get("evaluations") or []
    if "epochs" not in wanted or "steps" in wanted or not evaluations or not evaluations[-1].get("epoch"):
        return None
    last = evaluations[-1]
    steps_per_epoch = last["step"] / last["epoch"]
    slack = (len(evaluations) + 1) / steps_per_epoch + 0.01  # the rounding up, and 2 decimals
    if -0.01 <= last["epoch"] - int(wanted["epochs"]) < slack:
        return None
    return f"epochs about {last['epoch']:g} (now {wanted['epochs']})"


def check_reuse(specs: list[RunSpec], output_dir: Path) -> None:
    """Refuses a folder whose runs were trained with other settings than the study's now. A run copied
    from `reuse_runs_from` (its reused.json) is not: that study's data and training were checked."""
    conflicts = [(spec.run_dir.name, why) for spec in specs if not (spec.run_dir / REUSED).is_file()
                 and (why := settings_conflict(spec.run_dir, spec.args))]
    if conflicts:
        run, why = conflicts[0]
        raise PresetError(f"output_dir={output_dir}: {len(conflicts)} of its runs were trained with other "
                          f"settings ({run}: {why}); give this scale its own output_dir= (the default "
                          "folder names the epochs= and image_size= overrides).")


def execute(spec: RunSpec) -> dict | None:
    """One run, holding its lock: `train_run`, then its test-domain evaluations; its record, or None when
    another process holds the lock (it trains the run now)."""
    from filelock import Timeout

    lock = launch.run_lock(spec.run_dir)
    try:
        lock.acquire(timeout=0)
    except Timeout:
        print(f"{spec.run_dir.name}: skipped, training in another process (its lock "
              f"{launch.lock_path(spec.run_dir).name} is held).", flush=True)
        return None
    try:
        values = {"device": spec.device} if spec.device else {}
        train_run(spec.run_dir, spec.args, values, list(spec.passthrough))
        for domain in spec.domains:
            evaluate_in_domain(spec.run_dir, spec.env, domain, spec.background_dir, spec.max_return,
                               spec.device)
        return record_of(spec)
    finally:
        lock.release()


def warn_emulated_bf16(name: str, preset: dict, study: dict, overrides: Overrides,
                       values: dict[str, str]) -> None:
    """One line before a bf16 study trains on a CPU that emulates bf16 (every run then several times
    slower than in fp32, docs/performance.md), naming the override that avoids it and where it writes."""
    if precision_of(study) != "bf16":
        return
    device = values.get("device")
    if device is None:
        import torch

        device = "cuda" if torch.cuda.is_available() else "cpu"
    if device != "cpu" or train.cpu_has_bf16():
        return
    where = "" if "output_dir" in values else \
        f", in {default_output_dir(name, preset, replace(overrides, precision='fp32'))}"
    print(f"warning: study {name} trains in bf16 on a CPU without bf16 instructions (neither AVX512-BF16 "
          f"nor AMX), where autocast emulates bf16, several times slower than fp32 (docs/performance.md); "
          f"`precision=fp32` trains its runs in fp32{where}", file=sys.stderr, flush=True)


def run(values: dict[str, str], passthrough: list[str]) -> int:
    name = values["study"]
    preset = load_preset("study", name)
    overrides = Overrides.of(values)
    study = overrides.apply(preset)
    check_study(name, study, overrides)
    how = launch.launch_of(values)
    output_dir = Path(values["output_dir"]) if "output_dir" in values else \
        default_output_dir(name, preset, overrides)
    data = datasets_of(study, values)
    specs = plan_runs(study, output_dir, data, values, passthrough)
    check_reuse(specs, output_dir)  # before anything is collected or trained
    warn_emulated_bf16(name, preset, study, overrides, values)
    output_dir.mkdir(parents=True, exist_ok=True)
    (output_dir / OVERRIDES_FILE).unlink(missing_ok=True)
    if overrides.record():
        (output_dir / OVERRIDES_FILE).write_text(json.dumps(overrides.record(), indent=2))
    reused = reuse_runs(study, output_dir, specs, overrides)  # copied first: record_of finds them
    for keys in data.values():  # every dataset first: collection, then the long part
        if not make_dataset(study, keys):
            raise PresetError(f"Making the dataset of study '{name}' failed.")
    if specs[0].domains:
        envs = {demos: resolve_dataset(selection_of(keys)).metadata["env"] for demos, keys in data.items()}
        specs = [replace(spec, env=envs[spec.demos]) for spec in specs]
    oracle = oracle_on_eval_seeds(study, largest(data), output_dir)  # here, before any job
    report = shlex.join(["lerobot", "report", f"studies={name}", f"study_dirs={output_dir}"])
    progress = Progress(len(specs), sum(not (spec.run_dir / "protocol.json").is_file() for spec in specs),
                        earlier_walls(output_dir))
    labels = {spec.run_dir: progress.label(spec.policy, spec.seed, spec.demos) for spec in specs}
    if how.jobs:
        for spec in specs:  # the jobs print their own lines; this process, the runs it need not train
            if (spec.run_dir / "protocol.json").is_file():
                print(f"{labels[spec.run_dir]}: {reused_line(study, spec.run_dir, reused)}", flush=True)
        todo = [spec for spec in specs if record_of(spec) is None]
        submitted = launch.submit(todo, how, output_dir / "jobs", f"study-{name}", execute)
        if not how.wait:
            print(f"\n{len(submitted)} jobs submitted (logs in {output_dir / 'jobs'}). The finished runs so "
                  f"far: {report}; run this command again once the jobs end to write study.json (it skips "
                  "queued, running and finished runs).")
            return 0
        failed = launch.wait(submitted)
        for spec, _ in submitted:
            record = record_of(spec)
            if record is not None and "wall_s" in record:
                progress.finished(labels[spec.run_dir], record["wall_s"], record)
        if failed:
            raise PresetError(f"{len(failed)} of the study's jobs failed: {'; '.join(failed)}")
    else:
        for spec in specs:
            label = labels[spec.run_dir]
            trained = not (spec.run_dir / "protocol.json").is_file()
            if trained:
                progress.started(label, spec.run_dir, spec.args)
            else:
                print(f"{label}: {reused_line(study, spec.run_dir, reused)}", flush=True)
            start = time.time()
            record = execute(spec)
            if trained and record is not None:
                progress.finished(label, time.time() - start, record)
            elif trained:  # another process trains it
                progress.left = max(0, progress.left - 1)
    for spec in specs:
        if record_of(spec) is not None:
            launch.clear_marker(spec.run_dir, None)
    results, missing = results_of(study, specs)
    if missing:
        print(f"\n{len(missing)} of {len(specs)} runs are not finished ({', '.join(missing)}): they train "
              f"elsewhere. Run this command again once they end to write study.json; the finished runs so "
              f"far: {report}")
        return 0
    text = table(study, results)
    (output_dir / "study.md").write_text(text + "\n")
    # Each run's protocol.json holds its seeds and checkpoint hashes; the study adds data and versions.
    provenance = {**dataset_record(resolve_dataset(largest(data)).root), "versions": versions()}
    written = {"study": study, "provenance": provenance, "results": results, "oracle": oracle}
    if overrides.record():
        written["overrides"] = overrides.record()
    (output_dir / "study.json").write_text(json.dumps(written, indent=2))
    print("\n" + text + f"\n\n(written to {output_dir / 'study.md'} and study.json)")
    return 0


def reuse_runs(study: dict, output_dir: Path, specs: list[RunSpec], overrides: Overrides | None = None
               ) -> dict[Path, Path]:
    """`reuse_runs_from`: copies each run the other study finished into this study's folder (`reuse_run`),
    with its oracle.json and floor.json; the runs copied, by run folder, with where from."""
    if "reuse_runs_from" not in study:
        return {}
    reuse_caches(study, output_dir, overrides)
    copied = {}
    for spec in specs:
        source = reuse_source(study, output_dir, spec.policy, spec.seed, spec.demos, overrides)
        if can_reuse(source, spec.run_dir, list(spec.domains)):
            reuse_run(source, spec.run_dir, list(spec.domains))
            copied[spec.run_dir] = source
    return copied


def reused_line(study: dict, run_dir: Path, copied: dict[Path, Path]) -> str:
    """A run this invocation does not train: copied now from `reuse_runs_from`, or earlier, or finished."""
    if run_dir in copied:
        return f"reused from study {study['reuse_runs_from']} ({copied[run_dir]})"
    return reused_earlier(run_dir)


def reused_earlier(run_dir: Path) -> str:
    """`reused (finished earlier)`, or where its records were copied from."""
    if (run_dir / REUSED).is_file():
        return f"reused (copied earlier from {json.loads((run_dir / REUSED).read_text())['from']})"
    return "reused (finished earlier)"


def earlier_walls(output_dir: Path) -> list[float]:
    """The wall times of the study's finished runs recorded on a machine like this one (their
    provenance's `machine`), to time the runs left by before one finishes in this invocation: every run
    in its folder, also those of seeds that `seeds=` leaves out of this invocation (the same scale: other
    scales have their own folder)."""
    here, walls = machine(), []
    for found in sorted(output_dir.glob("*/protocol.json")):
        record = json.loads(found.read_text())
        if "wall_s" in record and (record.get("provenance") or {}).get("machine") == here:
            walls.append(float(record["wall_s"]))
    return walls


def estimated_run_s(args: dict[str, str]) -> float | None:
    """`lerobot train`'s estimate of one run (lfs_lerobot/estimate.py), None where it has none."""
    try:
        plan = train.TrainPlan(args)
    except UserError:
        return None
    env = plan.dataset.metadata.get("env") or {}
    if not env:
        return None
    run = train.run_estimate(plan.settings, env, plan.schedule, plan.protocol, plan.has_env)
    return None if run is None else run.total_s


class Progress:
    """The study's line per run as it starts and ends, with the time left."""

    def __init__(self, runs: int, to_train: int, earlier: list[float] | None = None):
        self.runs, self.left, self.index = runs, to_train, 0
        self.walls: list[float] = []  # the runs finished in this invocation
        self.earlier = earlier or []  # the study's runs finished before it, on a machine like this one

    def label(self, policy: str, seed: int, demos: int | None) -> str:
        self.index += 1
        return f"run {self.index}/{self.runs} {policy}" + ("" if demos is None else f" {demos} demos") + \
            f" seed {seed}"

    def time_left(self, per_run_s: float | None, estimated: bool = False) -> str:
        if not self.left:
            return "none left"
        if per_run_s is None:
            return f"{self.left} run(s) left"
        return f"about {duration(per_run_s * self.left)} left" + (" (estimate)" if estimated else "")

    def started(self, label: str, run_dir: Path, args: dict[str, str]) -> None:
        resuming = " (continuing from its last checkpoint)" if train.resume_config(run_dir).is_file() else ""
        line = f"{label}: started{resuming}"
        if not self.walls and self.earlier:  # lerobot train's rates are one machine's: these are this one's
            line += (f"; {self.time_left(statistics.mean(self.earlier))} (timed by {len(self.earlier)} "
                     "earlier run(s) of this study on a machine like this one)")
        elif not self.walls:  # nothing finished yet to time the rest by
            line += f"; {self.time_left(estimated_run_s(args), estimated=True)}"
        print(line, flush=True)

    def finished(self, label: str, wall_s: float, summary: dict) -> None:
        self.walls.append(wall_s)
        self.left = max(0, self.left - 1)
        value = summary["top_k_mean"]
        shown = f"{100 * value:.1f}%" if summary["metric"] == "success" else f"{value:.1f}"
        print(f"{label}: finished in {duration(wall_s)}, top-{TOP_K} mean {shown}; "
              f"{self.time_left(statistics.mean(self.walls))}", flush=True)


def train_run(run_dir: Path, args: dict[str, str], values: dict[str, str], passthrough: list[str]) -> dict:
    """One run of `lerobot train` (protocol=paper) into `run_dir`, or the finished one's protocol.json.
    An interrupted run continues from its last checkpoint (`resume=true`; one that saved none starts
    over). Its wall time, `wall_s`, adds up its attempts, an interrupted one counted up to the last file
    it wrote (the work that was kept). Its `settings` (the keys that shape what it learns) are recorded
    in the attempts file and then in protocol.json (`check_reuse`)."""
    report = run_dir / "protocol.json"
    if not report.is_file():
        resumable = train.resume_config(run_dir).is_file()
        earlier = _interrupted_wall_s(run_dir) if resumable else 0.0
        if not resumable:
            shutil.rmtree(run_dir, ignore_errors=True)
        settings = run_settings(args)
        args = {**args, "output_dir": str(run_dir), "protocol": "paper"}
        if resumable:
            args["resume"] = "true"
        if "device" in values:
            args["device"] = values["device"]
        start = time.time()
        run_dir.parent.mkdir(parents=True, exist_ok=True)
        _attempts(run_dir).write_text(json.dumps({"earlier_s": earlier, "started": start,
                                                  "settings": settings}))
        if train.run(args, passthrough) != 0:
            raise PresetError(f"Training {args['policy']} with seed {args['seed']} failed; see the output "
                              "above.")
        summary = json.loads(report.read_text())
        report.write_text(json.dumps({**summary, "wall_s": earlier + time.time() - start,
                                      "resumed": resumable, "settings": settings}, indent=2))
        _attempts(run_dir).unlink()
    return json.loads(report.read_text())


def _attempts(run_dir: Path) -> Path:
    """Beside the run folder: LeRobot refuses to start a new run in an existing folder."""
    return run_dir.with_name(f"{run_dir.name}.attempts.json")


def _interrupted_wall_s(run_dir: Path) -> float:
    """The time the interrupted attempts kept: from each start to the last file the run wrote."""
    if not _attempts(run_dir).is_file():
        return 0.0
    attempts = json.loads(_attempts(run_dir).read_text())
    last_write = max(p.stat().st_mtime for p in run_dir.rglob("*") if p.is_file())
    return attempts["earlier_s"] + max(0.0, last_write - attempts["started"])
