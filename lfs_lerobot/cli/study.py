"""`lerobot study study=<preset> [output_dir=DIR]`: policies x seeds on one dataset, as a table.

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
left; before one has finished, `lerobot train`'s estimate), `run 1/6 lfs seed 1: reused (finished
earlier)`.
"""

from __future__ import annotations

import json
import shutil
import statistics
import time
from pathlib import Path
from typing import Any

from lfs_lerobot.cli import collect, record, train
from lfs_lerobot.cli.args import WRITABLE_FOLDER, Command
from lfs_lerobot.cli.resolve import ENV_OVERRIDES, default_root, resolve_dataset
from lfs_lerobot.estimate import duration
from lfs_lerobot.presets import PresetError, UserError, load_preset
from lfs_lerobot.protocol import FIRST_EVAL_SEED, TOP_K, ProtocolConfig, evaluate_in_domain
from lfs_lerobot.provenance import dataset_record, versions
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
    },
    required=("study",),
    values={"root": WRITABLE_FOLDER},  # its datasets are collected there (and beside it, per demo count)
)


# Committed study records (protocol.json, domain_*.json, oracle.json, floor.json; no weights).
COMMITTED_RUNS = Path("docs/results/runs")
REUSED = "reused.json"  # in a run folder whose records were copied from another study's


def study_folder(name: str) -> Path:
    """Where study `name`'s records are read: runs/study-<name> when it exists, else the committed
    docs/results/runs/study-<name> when that does."""
    local, committed = Path(f"runs/study-{name}"), COMMITTED_RUNS / f"study-{name}"
    return committed if not local.exists() and committed.exists() else local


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


def check_study(name: str, study: dict) -> None:
    """The preset's keys and values, before anything is collected or trained."""
    for key in ("description", "dataset", "policies", "seeds"):
        if key not in study:
            raise PresetError(f"Study preset '{name}' has no `{key}:`.")
    load_preset("dataset", study["dataset"])
    for policy in study["policies"]:
        load_preset("policy", policy)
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
        check_reuse(name, study)


def collected_episodes(study: dict) -> int:
    """The demonstrations of a study without `demos:` (its collect or record keys, else its dataset's)."""
    default = load_preset("dataset", study["dataset"]).get("collect", {}).get("episodes", 100)
    return int((study.get("collect") or study.get("record") or {}).get("episodes", default))


def run_train_keys(study: dict, demos: int | None) -> dict[str, str]:
    """The `train:` keys of the study's runs on `demos` demonstrations, epochs filled in."""
    keys = _strings(study.get("train", {}))
    return demos_schedule(keys, 1, 1) if demos is None else demos_schedule(keys, demos, max(study["demos"]))


def check_reuse(name: str, study: dict) -> None:
    """`reuse_runs_from:` names a study whose runs are this study's: the same data, the same training."""
    source = str(study["reuse_runs_from"])
    where = f"Study preset '{name}': reuse_runs_from: {source}"
    if source == name:
        raise PresetError(f"{where}: a study cannot reuse its own runs.")
    other = load_preset("study", source)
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


def _source_folders(study: dict, output_dir: Path) -> list[Path]:
    """Where the records of `reuse_runs_from` may be: beside this study's folder, under runs/, committed."""
    folder = f"study-{study['reuse_runs_from']}"
    found: list[Path] = []
    for candidate in (output_dir.parent / folder, Path("runs") / folder, COMMITTED_RUNS / folder):
        if candidate.is_dir() and not any(candidate.resolve() == f.resolve() for f in found):
            found.append(candidate)
    return found


def reuse_source(study: dict, output_dir: Path, policy: str, seed: int, demos: int | None) -> Path | None:
    """The other study's finished run that is this one (`reuse_runs_from`), or None."""
    if "reuse_runs_from" not in study:
        return None
    other = load_preset("study", str(study["reuse_runs_from"]))
    if policy not in other["policies"] or seed not in other["seeds"]:
        return None
    if demos is not None and demos != collected_episodes(other):
        return None
    for folder in _source_folders(study, output_dir):
        if (folder / run_name(policy, seed) / "protocol.json").is_file():
            return folder / run_name(policy, seed)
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


def reuse_caches(study: dict, output_dir: Path) -> None:
    """The other study's oracle.json and floor.json (the same env and evaluation seeds), where this
    study has none."""
    for name in ("oracle.json", "floor.json"):
        for folder in _source_folders(study, output_dir):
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
    `oracle.json`); None for data without a simulated oracle (teleoperated)."""
    cached = output_dir / "oracle.json"
    episodes = eval_episodes(study)
    if (figure := _read_cache(cached, episodes)) is not None:
        return figure
    from lfs_lerobot.cli.resolve import resolve_dataset
    from lfs_lerobot.oracles.factory import make_oracle

    preset = load_preset("dataset", study["dataset"])
    if "oracle" not in preset:  # teleoperated: no dataset needed to say so (a fresh clone's report)
        return None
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


def finished_record(name: str, output_dir: Path, values: dict[str, str] | None = None) -> dict | None:
    """What study.json will hold (without its provenance), for the runs finished so far in `output_dir`
    (none trained here), in the study's order; None when none has. `missing`: the runs still to run."""
    study = load_preset("study", name)
    counts = study.get("demos") or [None]
    results: dict[str, list[dict]] = {}
    missing = []
    domains = [d for d in study.get("eval_domains", []) if d != "none"]
    for seed in study["seeds"]:
        for demos in counts:
            for policy in study["policies"]:
                run_dir = output_dir / run_name(policy, seed, demos)
                found = [run_dir / "protocol.json", *(run_dir / f"domain_{d}.json" for d in domains)]
                source = None if found[0].is_file() else reuse_source(study, output_dir, policy, seed, demos)
                if source is not None:  # not copied yet: read where it is
                    found = [source / f.name for f in found]
                if not all(f.is_file() for f in found):
                    missing.append(run_dir.name)
                    continue
                run = {**json.loads(found[0].read_text()), "seed": seed}
                if demos is not None:
                    run["demos"] = demos
                if domains:
                    run["domains"] = {d: json.loads(f.read_text())
                                      for d, f in zip(domains, found[1:], strict=True)}
                results.setdefault(policy, []).append(run)
    if not results:
        return None
    data = data_keys(study, values or {})
    if counts != [None]:
        root = Path(data["root"]) if "root" in data else default_root(study["dataset"], data)
        data = {**data, "root": str(demos_root(root, max(counts)))}
    results = {policy: results[policy] for policy in study["policies"] if policy in results}
    return {"study": study, "results": results, "missing": missing,
            "oracle": oracle_on_eval_seeds(study, selection_of(data), output_dir)}


def run(values: dict[str, str], passthrough: list[str]) -> int:
    name = values["study"]
    study = load_preset("study", name)
    check_study(name, study)
    output_dir = Path(values.get("output_dir", f"runs/study-{name}"))
    base = data_keys(study, values)
    counts = study.get("demos") or [None]
    data: dict[int | None, dict[str, str]] = {}
    for demos in counts:  # every dataset first: collection, then the long part
        data[demos] = dict(base)
        if demos is not None:
            root = Path(values["root"]) if "root" in values else default_root(study["dataset"], base)
            data[demos].update(episodes=str(demos), root=str(demos_root(root, demos)))
        if not make_dataset(study, data[demos]):
            raise PresetError(f"Making the dataset of study '{name}' failed.")
    domains = [d for d in study.get("eval_domains", ["none"]) if d != "none"]
    background_dir = str(Path(study["background_dir"]).expanduser().resolve()) \
        if "background_dir" in study else None
    max_return = load_preset("dataset", study["dataset"]).get("eval", {}).get("max_return")
    train_keys = _strings(study.get("train", {}))
    if "reuse_runs_from" in study:
        reuse_caches(study, output_dir)
    order = [(policy, seed, demos) for seed in study["seeds"]  # seed-major: a partly finished study
             for demos in counts for policy in study["policies"]]  # already compares the policies
    sources = {run: reuse_source(study, output_dir, *run) for run in order}
    to_train = [run for run in order if not (output_dir / run_name(*run) / "protocol.json").is_file()
                and not can_reuse(sources[run], output_dir / run_name(*run), domains)]
    progress = Progress(len(order), len(to_train))
    results: dict[str, list[dict]] = {}
    for policy, seed, demos in order:
        selection = selection_of(data[demos])
        train_args = train_keys if demos is None else demos_schedule(train_keys, demos, max(counts))
        run_dir = output_dir / run_name(policy, seed, demos)
        label = progress.label(policy, seed, demos)
        args = {**selection, **train_args, "policy": policy, "seed": str(seed)}
        source = sources[policy, seed, demos]
        if (run_dir / "protocol.json").is_file():
            print(f"{label}: {reused_earlier(run_dir)}", flush=True)
        elif can_reuse(source, run_dir, domains):
            reuse_run(source, run_dir, domains)
            print(f"{label}: reused from study {study['reuse_runs_from']} ({source})", flush=True)
        else:
            progress.started(label, run_dir, args)
        start = time.time()
        trained = not (run_dir / "protocol.json").is_file()
        summary = train_run(run_dir, args, values, passthrough)
        record = {**summary, "seed": seed, **({} if demos is None else {"demos": demos})}
        if domains:
            env = resolve_dataset(selection).metadata["env"]
            record["domains"] = {d: evaluate_in_domain(run_dir, env, d, background_dir, max_return,
                                                       values.get("device")) for d in domains}
        if trained:
            progress.finished(label, time.time() - start, summary)
        results.setdefault(policy, []).append(record)
    results = {policy: results[policy] for policy in study["policies"]}
    text = table(study, results)
    (output_dir / "study.md").write_text(text + "\n")
    largest = selection_of(data[counts[-1]])
    oracle = oracle_on_eval_seeds(study, largest, output_dir)
    # Each run's protocol.json holds its seeds and checkpoint hashes; the study adds data and versions.
    provenance = {**dataset_record(resolve_dataset(largest).root), "versions": versions()}
    (output_dir / "study.json").write_text(json.dumps({"study": study, "provenance": provenance,
                                                       "results": results, "oracle": oracle}, indent=2))
    print("\n" + text + f"\n\n(written to {output_dir / 'study.md'} and study.json)")
    return 0


def reused_earlier(run_dir: Path) -> str:
    """`reused (finished earlier)`, or where its records were copied from."""
    if (run_dir / REUSED).is_file():
        return f"reused (copied earlier from {json.loads((run_dir / REUSED).read_text())['from']})"
    return "reused (finished earlier)"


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

    def __init__(self, runs: int, to_train: int):
        self.runs, self.left, self.index = runs, to_train, 0
        self.walls: list[float] = []  # the runs finished in this invocation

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
        if not self.walls:  # nothing finished yet to time the rest by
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
    it wrote (the work that was kept)."""
    report = run_dir / "protocol.json"
    if not report.is_file():
        resumable = train.resume_config(run_dir).is_file()
        earlier = _interrupted_wall_s(run_dir) if resumable else 0.0
        if not resumable:
            shutil.rmtree(run_dir, ignore_errors=True)
        args = {**args, "output_dir": str(run_dir), "protocol": "paper"}
        if resumable:
            args["resume"] = "true"
        if "device" in values:
            args["device"] = values["device"]
        start = time.time()
        run_dir.parent.mkdir(parents=True, exist_ok=True)
        _attempts(run_dir).write_text(json.dumps({"earlier_s": earlier, "started": start}))
        if train.run(args, passthrough) != 0:
            raise PresetError(f"Training {args['policy']} with seed {args['seed']} failed; see the output "
                              "above.")
        summary = json.loads(report.read_text())
        report.write_text(json.dumps({**summary, "wall_s": earlier + time.time() - start,
                                      "resumed": resumable}, indent=2))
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
