"""How long a run or a collection will take, from rates measured on this project's CPU machine.

Every rate is in one table, `CpuRates` (the instance `CPU`), each with where it was measured: on a
2-core Intel Xeon (AMX), the machine of docs/results/speed.md. On another CPU, and on a GPU above
all, the figures are only this machine's; `lerobot train` says so when device=cuda or mps.

The model, kept to what the table measures:
- a training step: the lfs_aug step at 84 and 256 px (batch 256, frame stack 3), interpolated linearly
  in pixels (side^2) between the two sides (proportional to side^2 outside them), proportional to the
  frames per step (batch x frame stack), times the data loader's overhead;
- an evaluation: episodes x episode length policy steps, each one rendered frame of the policy's camera
  at the task's rendering rate, with the envs across the cores (the evaluator's default);
- a collection: every camera's frame of every step rendered, the workers across the cores, then the
  frames written to video one by one;
- a start-up cost per run (and the compile's), and a margin: what a committed run took beyond all that.
Physics, the oracle and the policy's inference are in the measured evaluation rate only; the
collection leaves them out (small beside rendering at these sizes, docs/results/speed.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

HOUR_S = 3600.0
SIDES = (84, 256)  # the frame sides the step was measured at


@dataclass(frozen=True)
class CpuRates:
    """Rates of a CPU like this project's (2 cores); each field says where it was measured."""

    # Seconds per lfs_aug training step, batch 256, frame stack 3, by mode and frame side:
    # docs/results/speed.md (bench/speed.py, an otherwise idle machine): "fp32" its default path,
    # "compiled" the ConvNet through torch.compile (compile_encoder, fp32), "bf16" use_amp (not compiled).
    step_s: dict[str, dict[int, float]] = field(default_factory=lambda: {
        "fp32": {84: 0.524, 256: 8.188}, "compiled": {84: 0.409, 256: 7.302},
        "bf16": {84: 0.348, 256: 3.381}})
    step_batch: int = 256
    step_frame_stack: int = 3
    # lerobot-train's data loader (frame cache, 2 workers on the same 2 cores) over batches in memory:
    # issue 34's measurement, 1.053 vs 0.908 s per step (speed.md's loader table gives 1.24x).
    loader_factor: float = 1.16
    # Rendered frames per second, one camera, one process, by task and (side, render_quality):
    # speed.md's rendering table for 84 default, 84 fast and 256 default; 256 fast is half of 84 fast,
    # the ratio of the two measured side by side in one process here (pen, reacher, walker, finger:
    # 0.2-1.0, on a loaded machine: rough).
    render_fps: dict[str, dict[tuple[int, str], float]] = field(default_factory=lambda: {
        "pen": {(256, "default"): 16.5, (84, "default"): 19.4, (84, "fast"): 225.3, (256, "fast"): 112.6},
        "relocate": {(256, "default"): 17.5, (84, "default"): 19.2, (84, "fast"): 270.6,
                     (256, "fast"): 135.3},
        "reacher_easy": {(256, "default"): 39.6, (84, "default"): 47.9, (84, "fast"): 315.2,
                         (256, "fast"): 157.6},
        "walker_stand": {(256, "default"): 33.0, (84, "default"): 34.0, (84, "fast"): 258.1,
                         (256, "fast"): 129.0},
        "cheetah_run": {(256, "default"): 39.8, (84, "default"): 30.9, (84, "fast"): 219.4,
                        (256, "fast"): 109.7},
        "finger_spin": {(256, "default"): 39.7, (84, "default"): 54.4, (84, "fast"): 292.8,
                        (256, "fast"): 146.4},
    })
    # Tasks that render like a measured one (the same model and camera).
    same_as: dict[str, str] = field(default_factory=lambda: {"walker_walk": "walker_stand"})
    # Evaluation policy steps per second over one process's rendering rate: speed.md's evaluation of
    # walker_stand at 84 px fast, 2 envs (the default): 58.2 episodes of 500 steps a minute (485 steps/s)
    # against 258.1 rendered frames/s; the policy's inference and the physics are in it.
    eval_speedup: float = 1.88
    # Collection: the env alone in one process per core steps 2.10x one process (speed.md, 2 cores).
    collect_speedup_per_core: float = 1.05
    # Writing one camera's frame to the dataset's video, by side: `lerobot collect`'s "writing dataset"
    # phase on this machine (adroit_pen, 2 cameras x 100 frames an episode: 1.74 s/episode at 256 px,
    # 1.0 s/episode at 84 px).
    write_s_per_frame: dict[int, float] = field(default_factory=lambda: {84: 0.005, 256: 0.0087})
    # Starting the collection's 2 worker processes in a fresh process: the forkserver imports torch,
    # LeRobot and this package once (lfs_lerobot/workers.py), then each worker builds its simulator.
    # bench/worker_start.py, idle (medians of 2): 2 tiny episodes took 9.5 s with 2 workers, 2.9 s in the
    # calling process. A later start in the same process, the forkserver running, costs 0.4 s.
    worker_start_s: float = 6.6
    # Starting an evaluation's 2 parallel envs (LeRobot's AsyncVectorEnv, forked from the same server):
    # the same bench, idle: 12 steps of the same env took 9.9 s with 2 envs, 1.0 s with 1 (0.7 s more than
    # 1 env again, the server running: a study's later runs).
    env_start_s: float = 8.9
    # Per run: lerobot-train's start-up and the evaluator's (two 6-step runs of a 2-episode 32 px dataset
    # through `lerobot study` here, on a loaded machine: 25 and 37 s in all).
    start_s: float = 30.0
    # The ConvNet's one-time compile (compile_encoder): speed.md, 20 s at 84 px (10 at 256).
    compile_s: float = 20.0
    # What a real run takes beyond all of the above, as a fraction of training + evaluation: the fastest
    # committed 84-px DMC run (docs/results/runs/study-data_efficiency_finger_spin/
    # lfs_aug-25demos-seed1: 1176 compiled steps, 6 x 10 episodes) took 772 s where the rates give
    # 612 s + 30 s + 20 s. Other jobs on the machine slow every part (most committed runs took longer).
    margin: float = 0.18
    cores: int = 2
    # The machine all of the above was measured on (docs/results/speed.md), as `provenance.machine()`
    # describes one: its vendor in the CPU model, and the instruction its bf16 step used.
    machine: str = "a 2-core Intel Xeon with AMX"
    machine_vendor: str = "Intel"
    machine_flag: str = "amx_tile"


CPU = CpuRates()


def measured_on(machine: dict, rates: CpuRates = CPU) -> bool:
    """Whether `machine` (`provenance.machine()`) is a machine like the one the rates were measured on."""
    return (rates.machine_vendor in str(machine.get("cpu"))
            and rates.machine_flag in machine.get("cpu_flags", []) and machine.get("cores") == rates.cores)


def mode(use_amp: bool, compiled: bool) -> str:
    """The measured step that a run's precision and compile setting use."""
    return "bf16" if use_amp else "compiled" if compiled else "fp32"


def step_seconds(side: int, batch_size: int, frame_stack: int, step_mode: str,
                 rates: CpuRates = CPU) -> float:
    """One training step with the loader: the measured step scaled to `side` and the frames per step."""
    measured = rates.step_s[step_mode]
    small, large = SIDES
    pixels = side * side
    if pixels <= small * small:
        at_side = measured[small] * pixels / (small * small)
    elif pixels >= large * large:
        at_side = measured[large] * pixels / (large * large)
    else:
        fraction = (pixels - small * small) / (large * large - small * small)
        at_side = measured[small] + fraction * (measured[large] - measured[small])
    frames = (batch_size * frame_stack) / (rates.step_batch * rates.step_frame_stack)
    return at_side * frames * rates.loader_factor


def render_rate(task: str, side: int, quality: str, rates: CpuRates = CPU) -> tuple[float, str]:
    """Frames per second of one camera, and a note when the task or side was not measured."""
    known = rates.same_as.get(task, task)
    note = ""
    if known not in rates.render_fps:
        known = min(rates.render_fps, key=lambda t: rates.render_fps[t][(84, "fast")])
        note = f"task {task} not measured: {known}'s rate"
    by_side = rates.render_fps[known]
    nearest = min(SIDES, key=lambda s: abs(s - side))
    if nearest != side:
        note = "; ".join(filter(None, [note, f"{side} px not measured: {nearest} px's rate"]))
    return by_side[(nearest, quality if quality == "fast" else "default")], note


@dataclass
class Estimate:
    """Seconds by part, with how each was reckoned."""

    parts: dict[str, float]
    how: dict[str, str]
    notes: list[str] = field(default_factory=list)

    @property
    def total_s(self) -> float:
        return sum(self.parts.values())

    def lines(self, title: str) -> list[str]:
        """`title: <total>`, then one line per part and one per note."""
        width = max(map(len, self.parts))
        return [f"{title}: {duration(self.total_s)}",
                *(f"  {name.ljust(width)}  {duration(s).ljust(8)}  {self.how[name]}"
                  for name, s in self.parts.items()),
                *(f"  ({note})" for note in self.notes)]


def train_estimate(steps: int, side: int, batch_size: int, frame_stack: int, step_mode: str,
                   evaluations: int, episodes: int, episode_length: int, task: str, quality: str,
                   rates: CpuRates = CPU) -> Estimate:
    """A `lerobot train` run of the LfS ConvNet (the one policy measured): its steps, its evaluations,
    the start-up."""
    parts, how, notes = {}, {}, []
    per_step = step_seconds(side, batch_size, frame_stack, step_mode, rates)
    parts["training"] = steps * per_step
    how["training"] = (f"{steps} steps x {per_step:.3f} s (lfs_aug's step at {side} px, batch {batch_size}, "
                       f"{frame_stack} frame(s), {step_mode}, loader x{rates.loader_factor})")
    if evaluations:
        fps, note = render_rate(task, side, quality, rates)
        per_s = fps * rates.eval_speedup
        frames = evaluations * episodes * episode_length
        parts["evaluation"] = frames / per_s
        how["evaluation"] = (f"{evaluations} x {episodes} episodes x {episode_length} steps at {per_s:.0f} "
                             f"steps/s ({task}, {side} px, {quality} rendering)")
        if note:
            notes.append(note)
    measured = sum(parts.values())
    parts["start"] = rates.start_s + (rates.compile_s if step_mode == "compiled" else 0.0)
    compiled = ", the compile" if step_mode == "compiled" else ""
    how["start"] = f"lerobot-train's and the evaluator's start-up{compiled}"
    parts["margin"] = rates.margin * measured
    how["margin"] = (f"+{100 * rates.margin:.0f}% of training and evaluation (what a committed run took "
                     "beyond these rates)")
    return Estimate(parts, how, notes)


def collect_estimate(episodes: int, episode_length: int, cameras: int, task: str, side: int, quality: str,
                     workers: int, rates: CpuRates = CPU) -> Estimate:
    """A `lerobot collect` of `episodes` episodes: the rollouts' rendering, then the video writing."""
    fps, note = render_rate(task, side, quality, rates)
    processes = max(1, min(workers, rates.cores, episodes))
    per_s = fps * processes * (rates.collect_speedup_per_core if processes > 1 else 1.0)
    frames = episodes * episode_length * cameras
    nearest = min(SIDES, key=lambda s: abs(s - side))
    write = rates.write_s_per_frame[nearest] * (side * side) / (nearest * nearest)
    parts = {"rollouts": frames / per_s, "writing": frames * write}
    how = {"rollouts": f"{episodes} episodes x {episode_length} steps x {cameras} camera(s) at "
                       f"{per_s:.0f} frames/s ({task}, {side} px, {quality} rendering, {processes} "
                       "process(es))",
           "writing": f"{frames} frames x {1000 * write:.1f} ms"}
    if processes > 1:
        parts["start"] = rates.worker_start_s
        how["start"] = f"the {processes} worker processes' start-up (imports, simulator)"
    return Estimate(parts, how, [note] if note else [])


def _parallel_or_one(cores: int, episodes: int, one_s: float, start_s: float, rates: CpuRates) -> int:
    """One process per core (at most one per episode) where that beats one process on work that takes
    `one_s` in one, counting the processes' start-up `start_s`; else 1."""
    parallel = max(1, min(cores, episodes))
    processes = min(parallel, rates.cores)
    faster = processes > 1 and start_s + one_s / (processes * rates.collect_speedup_per_core) < one_s
    return parallel if faster else 1


def collect_workers(cores: int, episodes: int, episode_length: int, cameras: int, task: str, side: int,
                    quality: str, rates: CpuRates = CPU) -> int:
    """The collection's default worker count: one per core (at most one per episode), or 1 (the
    rollouts in the calling process) when a small job's rollouts take less time than the workers'
    start-up saves (the video writing is the same either way)."""
    fps, _ = render_rate(task, side, quality, rates)
    return _parallel_or_one(cores, episodes, episodes * episode_length * cameras / fps, rates.worker_start_s,
                            rates)


def eval_envs(cores: int, episodes: int, episode_length: int, cameras: int, task: str, side: int,
              quality: str, evaluations: int = 1, rates: CpuRates = CPU) -> int:
    """An evaluation's default parallel envs: one per core (at most one per episode), or 1 (stepped in
    the evaluating process) when the frames of its `evaluations` (the envs serve them all, started once)
    render in less time than starting the env workers saves."""
    fps, _ = render_rate(task, side, quality, rates)
    return _parallel_or_one(cores, episodes, evaluations * episodes * episode_length * cameras / fps,
                            rates.env_start_s, rates)


def duration(seconds: float) -> str:
    """12 s, 14.2 min, 3.1 h."""
    if seconds < 90:
        return f"{math.ceil(seconds)} s"
    if seconds < 1.5 * HOUR_S:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / HOUR_S:.1f} h"
