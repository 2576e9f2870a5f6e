"""The paper's evaluation protocol for behavior cloning, all of it in one place.

"Policies are evaluated every two epochs for a total of 100 epochs in simulation, and we report the
average performance over the 3 best epochs" (Hansen et al. 2023, Sec. 4.1). Here:

- the schedule: epochs convert to LeRobot optimizer steps from the dataset size and batch size, and
  `lerobot-train` saves a checkpoint at every evaluation point (`--save_freq`); its in-loop
  evaluation stays off (`--env_eval_freq=0`): it would start at the training seed, whose scenes can
  be the demonstrations' own (collection seeds 0..N-1);
- the evaluation: LeRobot's evaluation loop (`eval_policy`, what `lerobot-eval` runs) evaluates every
  saved checkpoint on the same fixed seeds, FIRST_EVAL_SEED + i for episode i, in this one process
  with the envs stepped across the cores (lfs_lerobot/evaluation.py);
- the metric: the mean of the TOP_K best evaluations of `metric` (return for DMControl, success rate
  for Adroit and the xArm; also return / `max_return`), written to `<run>/protocol.json`, with each
  checkpoint's sha256, its `train_loss` (lerobot-train's loss, mean over the steps since the previous
  checkpoint: train_loss.py) and a `provenance` block (the seeds, the dataset's fingerprint, the versions:
  provenance.py).

`protocol=final` keeps the seeds and the metric but evaluates the last checkpoint only.

Test domains (`evaluate_in_domain`, for the robustness studies): the TOP_K checkpoints that the
clean evaluation selected are evaluated again, on the same seeds, in an env with a distraction
(lfs_lerobot/envs/distraction.py), and their mean is the run's figure in that domain. The selection
never looks at the test domain.

A run's own seeds (`evaluate_on_own_seeds`, a check of the fixed seeds): the PVR pipeline the paper's
Adroit figures come from evaluates each run on seeds that start at its training seed
(`sample_paths(..., base_seed=config.seed)`), so each seed of a study sees other scenes. Here every
checkpoint of a finished run is evaluated again on `own_first_seed(seed)` + i, past the fixed seeds and
every collection seed, and the top-3 mean is taken as in the protocol.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lfs_lerobot import train_loss
from lfs_lerobot.evaluation import Evaluator, env_for_policy, parallel_envs
from lfs_lerobot.provenance import (
    checkpoint_sha256,
    encoder_record,
    provenance,
    test_domain,
    trained_on,
    trained_precision,
)

# Seed of the first evaluation episode: LeRobot's default seed, and past every collection seed.
FIRST_EVAL_SEED = 1000
TOP_K = 3
OWN_SEEDS_FOLDER = "protocol_own_seeds"
OWN_SEEDS_RECORD = "own_seeds.json"
PROTOCOLS = ("paper", "final")
METRICS = ("return", "success")


@dataclass
class ProtocolConfig:
    """The protocol's settings; a preset's `train:` / `eval:` sections or the command line override them."""

    # paper: evaluate every `eval_every_epochs`, report the top-3 mean; final: the last checkpoint only.
    protocol: str = "paper"
    # Passes over the dataset; converted to optimizer steps from the dataset size and batch size.
    epochs: int = 100
    # Epochs between evaluations (protocol=paper).
    eval_every_epochs: int = 2
    # Episodes per evaluation (the paper's DMControl protocol; Adroit presets set 25).
    eval_episodes: int = 10
    # What the top-k mean averages: "return" (DMControl) or "success" (Adroit, xArm).
    metric: str = "return"
    # The task's best possible return, to report return / max_return (DMControl: 1000); None: not reported.
    max_return: float | None = None

    def __post_init__(self) -> None:
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"protocol={self.protocol}: valid protocols are {', '.join(PROTOCOLS)}.")
        if self.metric not in METRICS:
            raise ValueError(f"metric={self.metric}: valid metrics are {', '.join(METRICS)}.")
        for name in ("epochs", "eval_every_epochs", "eval_episodes"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}={getattr(self, name)}: must be at least 1.")


@dataclass(frozen=True)
class Schedule:
    """Optimizer steps of a run and its evaluation points."""

    steps: int
    save_every: int  # steps between saved checkpoints, each one an evaluation point
    steps_per_epoch: float

    def evaluation_steps(self) -> list[int]:
        """The steps whose checkpoints are evaluated (LeRobot also saves the last step)."""
        return sorted({*range(self.save_every, self.steps + 1, self.save_every), self.steps})


def schedule(config: ProtocolConfig, frames: int, batch_size: int, steps: int | None = None) -> Schedule:
    """Epochs -> steps, and the evaluation points.

    With protocol=paper the evaluations are evenly spaced and the last one is at the end (the steps are
    rounded up to a multiple of the interval); with `steps` given, an evaluation falls every
    `eval_every_epochs` worth of steps. With protocol=final only the last checkpoint is evaluated.
    """
    steps_per_epoch = frames / batch_size
    if steps is not None and steps < 1:
        raise ValueError(f"steps={steps}: must be at least 1.")
    total = steps or math.ceil(config.epochs * steps_per_epoch)
    if config.protocol == "final":
        return Schedule(total, total, steps_per_epoch)
    if steps is not None:
        return Schedule(total, max(1, round(config.eval_every_epochs * steps_per_epoch)), steps_per_epoch)
    evaluations = max(1, round(config.epochs / config.eval_every_epochs))
    save_every = math.ceil(total / evaluations)
    return Schedule(evaluations * save_every, save_every, steps_per_epoch)


# ----------------------------------------------------------------------------- LeRobot's flags


def lerobot_train_flags(plan: Schedule) -> list[str]:
    """What the protocol asks of `lerobot-train`: the steps, a checkpoint at every evaluation point,
    no in-loop evaluation."""
    return [f"--steps={plan.steps}", "--env_eval_freq=0", f"--save_freq={plan.save_every}"]


def eval_flags(episodes: int, batch_size: int | None = None, env: dict[str, Any] | None = None) -> list[str]:
    """Episodes per evaluation and parallel envs (default: `parallel_envs`, for `env`'s settings)."""
    return [f"--eval.n_episodes={episodes}",
            f"--eval.batch_size={batch_size or parallel_envs(episodes, env)}"]


def lerobot_eval_flags(episodes: int, batch_size: int | None = None, seed: int = FIRST_EVAL_SEED,
                       env: dict[str, Any] | None = None) -> list[str]:
    """`lerobot-eval`'s episodes, parallel envs and the fixed seeds (episode i: `seed` + i)."""
    return [*eval_flags(episodes, batch_size, env), f"--seed={seed}"]


# ----------------------------------------------------------------------------- evaluation


def checkpoints(run_dir: Path) -> list[Path]:
    """The run's saved pretrained models, oldest first."""
    found = [p for p in (run_dir / "checkpoints").iterdir() if p.name.isdigit()]
    return [p / "pretrained_model" for p in sorted(found, key=lambda p: int(p.name))]


def _eval_info(run_dir: Path, folder: str, model: Path) -> Path:
    return run_dir / folder / f"step_{int(model.parent.name):06d}" / "eval_info.json"


def evaluate_checkpoints(run_dir: Path, env: dict[str, Any], episodes: int, seed: int, steps_per_epoch: float,
                         device: str | None = None, steps: set[int] | None = None,
                         folder: str = "protocol") -> list[dict[str, Any]]:
    """Every checkpoint (or those of `steps`) on the same `episodes` episodes seeded `seed`, `seed + 1`, ...
    in `env`; each evaluation's eval_info.json goes to `<run>/<folder>/step_<step>/`."""
    results = []
    evaluator: Evaluator | None = None  # made at the first checkpoint not yet evaluated
    losses = train_loss.read(run_dir)
    previous = 0
    models = checkpoints(run_dir)
    chosen = [m for m in models if steps is None or int(m.parent.name) in steps]
    pending = sum(not _eval_info(run_dir, folder, m).is_file() for m in chosen)  # one set of envs serves all
    try:
        for model in models:
            step = int(model.parent.name)
            since, previous = previous, step
            if model not in chosen:
                continue
            out = _eval_info(run_dir, folder, model).parent
            earlier = (out / "eval_info.json").is_file()  # a re-run after an interruption skips finished ones
            if not earlier:
                # the policy's camera(s) only: the other cameras' frames would be rendered and dropped
                evaluator = evaluator or Evaluator(env_for_policy(env, model), episodes, seed, device=device,
                                                   evaluations=pending)
                evaluator.evaluate(model, out)
            result = {**_result(out / "eval_info.json", step, steps_per_epoch),
                      "checkpoint_sha256": checkpoint_sha256(model)}
            print(checkpoint_line(result, folder, earlier), flush=True)
            loss = train_loss.mean_between(losses, since, step)
            if loss is not None:  # lerobot-train's loss, mean over the steps since the last checkpoint
                result["train_loss"] = loss
            results.append(result)
    finally:
        if evaluator is not None:
            evaluator.close()
    return results


def checkpoint_line(result: dict[str, Any], folder: str = "protocol", earlier: bool = False) -> str:
    """`checkpoint 000390 (epoch 2.0): return 512.3, success 0%`; in a test domain its name instead of the
    epoch (the clean record has it)."""
    where = f"epoch {result['epoch']}" if folder == "protocol" else folder.removeprefix("protocol_")
    return (f"checkpoint {result['step']:06d} ({where}): return {result['return']:.1f}, success "
            f"{100 * result['success']:.0f}%" + (" (evaluated earlier)" if earlier else ""))


def _result(info_file: Path, step: int, steps_per_epoch: float) -> dict[str, Any]:
    overall = json.loads(info_file.read_text())["overall"]
    return {"step": step, "epoch": round(step / steps_per_epoch, 2),
            "return": overall["avg_sum_reward"], "success": overall["pc_success"] / 100,
            "episodes": overall["n_episodes"]}


def top_k(results: list[dict[str, Any]], metric: str) -> list[dict[str, Any]]:
    """The TOP_K best evaluations of `metric`, best first (the earlier checkpoint wins a tie)."""
    return sorted(results, key=lambda r: r[metric], reverse=True)[:TOP_K]


def summarize(results: list[dict[str, Any]], metric: str, max_return: float | None) -> dict[str, Any]:
    """Mean of the TOP_K best evaluations of `metric` ("return" or "success")."""
    best = [r[metric] for r in top_k(results, metric)]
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


def run_protocol(run_dir: Path, env: dict[str, Any], plan: Schedule, config: ProtocolConfig,
                 device: str | None = None) -> dict[str, Any]:
    """Evaluate every checkpoint of a finished `lerobot-train` run in `env` (the settings its dataset
    recorded) on FIRST_EVAL_SEED.. ; write and print the summary."""
    results = evaluate_checkpoints(run_dir, env, config.eval_episodes, FIRST_EVAL_SEED, plan.steps_per_epoch,
                                   device)
    summary = summarize(results, config.metric, config.max_return)
    seeds = list(range(FIRST_EVAL_SEED, FIRST_EVAL_SEED + config.eval_episodes))
    last = checkpoints(run_dir)[-1]
    summary["provenance"] = {**provenance(seeds, dataset_root=trained_on(last), domain=test_domain(env)),
                             "precision": trained_precision(last), **encoder_record(last)}
    (run_dir / "protocol.json").write_text(json.dumps(summary, indent=2))
    print("\n" + report(summary) + f"\n(written to {run_dir / 'protocol.json'})")
    return summary


def evaluate_in_domain(run_dir: Path, env: dict[str, Any], distraction: str,
                       background_dir: str | None = None, max_return: float | None = None,
                       device: str | None = None) -> dict[str, Any]:
    """The checkpoints that `<run>/protocol.json` selected (its TOP_K clean evaluations), evaluated on the
    same seeds in `env` with `distraction`; their mean is the summary's `top_k_mean`. Written to
    `<run>/domain_<distraction>.json` (evaluations under `<run>/protocol_<distraction>/`); a finished
    one is read back."""
    written = run_dir / f"domain_{distraction}.json"
    if written.is_file():
        return json.loads(written.read_text())
    clean = json.loads((run_dir / "protocol.json").read_text())
    chosen = top_k(clean["evaluations"], clean["metric"])
    episodes = chosen[0]["episodes"]
    domain_env = {**env, "distraction": distraction, "background_dir": background_dir}
    start = time.time()
    results = evaluate_checkpoints(run_dir, domain_env, episodes, FIRST_EVAL_SEED, 1.0, device,
                                   steps={r["step"] for r in chosen}, folder=f"protocol_{distraction}")
    epochs = {r["step"]: r["epoch"] for r in chosen}  # the clean record's epochs (1.0 above is a placeholder)
    summary = summarize([{**r, "epoch": epochs[r["step"]]} for r in results], clean["metric"], max_return)
    seeds = list(range(FIRST_EVAL_SEED, FIRST_EVAL_SEED + episodes))
    last = checkpoints(run_dir)[-1]
    summary["provenance"] = {**provenance(seeds, dataset_root=trained_on(last),
                                          domain=test_domain(domain_env)), **encoder_record(last)}
    summary["wall_s"] = time.time() - start
    written.write_text(json.dumps(summary, indent=2))
    return summary


def own_first_seed(seed: int) -> int:
    """The first evaluation seed of a run trained with `seed`: 2000 for seed 0, 3000 for seed 1, ...; apart
    from the fixed seeds (FIRST_EVAL_SEED..) and from the collections' (below FIRST_EVAL_SEED)."""
    if seed < 0:
        raise ValueError(f"seed={seed}: training seeds are 0 or more.")
    return FIRST_EVAL_SEED * (seed + 2)


def evaluate_on_own_seeds(run_dir: Path, env: dict[str, Any], seed: int,
                          device: str | None = None) -> dict[str, Any]:
    """Every checkpoint of the finished run in `run_dir` (trained with `seed`) evaluated on as many episodes
    as its protocol.json, seeded `own_first_seed(seed)` + i; the top-3 mean of its metric. Written to
    `<run>/own_seeds.json` (evaluations under `<run>/protocol_own_seeds/`); a finished one is read back."""
    written = run_dir / OWN_SEEDS_RECORD
    if written.is_file():
        return json.loads(written.read_text())
    clean = json.loads((run_dir / "protocol.json").read_text())
    episodes = clean["evaluations"][0]["episodes"]
    steps_per_epoch = clean["evaluations"][-1]["step"] / clean["evaluations"][-1]["epoch"]
    first = own_first_seed(seed)
    start = time.time()
    results = evaluate_checkpoints(run_dir, env, episodes, first, steps_per_epoch, device,
                                   folder=OWN_SEEDS_FOLDER)
    summary = summarize(results, clean["metric"], None)
    last = checkpoints(run_dir)[-1]
    summary["provenance"] = {**provenance(list(range(first, first + episodes)), dataset_root=trained_on(last),
                                          domain=test_domain(env)), **encoder_record(last)}
    summary["wall_s"] = time.time() - start
    tmp = written.with_suffix(".tmp")
    tmp.write_text(json.dumps(summary, indent=2))
    tmp.replace(written)
    return summary
