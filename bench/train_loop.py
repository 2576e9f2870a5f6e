"""The whole `lerobot train` loop as it runs, beside the in-memory compiled step, and the kernel time of
each, every figure measured in this one run; written to docs/results/train_loop.md:

    .venv/bin/python bench/train_loop.py [--out docs/results/train_loop.md] [--quick]

1. Training (lfs_aug, batch 256, 84 px, compiled, lerobot train's default loader: 2 forked workers and
   the frame cache) on a two-camera Adroit pen dataset and a one-camera reacher one: seconds per step
   over a window after warm-up (the compile and the loader's start left out), the CPU time of
   lerobot-train and its workers in that window, the share of it spent in the kernel and the page
   faults per step; for these variants: every camera read and glibc's default allocator (the loop as it
   was), only the policy's camera, and only the policy's camera with the heap kept
   (cli/train.py ALLOCATOR_ENV, what `lerobot train` runs now).
2. The same step on one batch held in memory (the ConvNet compiled), in this process, beside them.
3. Evaluation (the protocol's evaluator, pen, 84 px, 2 envs): episodes per minute rendering every
   camera of the dataset against the policy's camera only, the same seeds, the same per-episode returns.

The datasets (10 pen episodes of the DAPG expert, 4 reacher episodes) are collected into a temporary
folder, or read from --pen-root / --reacher-root.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil
import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

from bench.speed import build_policy, compiled_steps, cpu_model  # noqa: E402

CAMERA = "observation.images.fixed"
VARIANTS = {  # label -> lerobot-train's environment on top of lerobot train's frame cache and loss record
    "every camera read, glibc's allocator (before)": {"LFS_READ_ALL_FEATURES": "1"},
    "the policy's camera only, glibc's allocator": {},
    "the policy's camera only, heap kept (lerobot train now)": None,  # None: cli/train.py ALLOCATOR_ENV
}


def collect(kind: str, root: Path) -> Path:
    from lfs_lerobot.cli import main

    if (root / "meta" / "info.json").is_file():
        return root
    if kind == "pen":
        dapg = REPO.parent / "shared" / "oracles" / "dapg" / "pen-v0.pickle"
        args = ["dataset=adroit_pen", "episodes=10", f"oracle_path={dapg}"]
    else:
        args = ["dataset=dmc_reacher_easy", "episodes=4"]
    assert main(["collect", *args, "image_size=84", "render_quality=fast", f"root={root}"]) == 0
    return root


def tree_times(pid: int) -> dict[int, tuple[str, float, float, int]]:
    """pid -> (role, user s, system s, minor page faults) of a process and its descendants."""
    found = {}
    top = psutil.Process(pid)
    for p in [top, *top.children(recursive=True)]:
        try:
            with p.oneshot():
                times = p.cpu_times()
                faults = int(Path(f"/proc/{p.pid}/stat").read_text().rsplit(")", 1)[1].split()[7])
                role = "lerobot-train" if p.pid == pid else "loader worker"
                found[p.pid] = (role, times.user, times.system, faults)
        except (psutil.Error, OSError):
            pass
    return found


def train_window(dataset: str, root: Path, run: Path, env: dict[str, str], warm: int, window: int) -> dict:
    """lerobot-train as `lerobot train` starts it, sampled from step `warm` to `warm + window`."""
    from lfs_lerobot import train_loss
    from lfs_lerobot.cli.train import ALLOCATOR_ENV, TrainPlan

    plan = TrainPlan({"policy": "lfs_aug", "dataset": dataset, "root": str(root), "seed": "1",
                      "steps": str(warm + window + 5), "protocol": "final", "output_dir": str(run)})
    args = [a for a in plan.lerobot_train_args() if not a.startswith("--policy.compile_encoder")]
    args += ["--policy.compile_encoder=true", "--log_freq=1000"]
    loss_log = run / train_loss.FILE_NAME
    child_env = {**os.environ, "LFS_FRAME_CACHE": "1", train_loss.ENV: str(loss_log),
                 **(ALLOCATOR_ENV if env is None else env)}
    script = Path(sys.executable).with_name("lerobot-train")
    process = subprocess.Popen([str(script), *args], env=child_env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)

    def steps() -> int:
        return len(loss_log.read_text().splitlines()) if loss_log.is_file() else 0

    try:
        while steps() < warm:
            if process.poll() is not None:
                raise RuntimeError(f"lerobot-train ended early ({process.returncode}): {' '.join(args)}")
            time.sleep(0.1)
        before, start, first = tree_times(process.pid), time.perf_counter(), steps()
        while steps() < first + window:
            time.sleep(0.05)
        after, seconds, last = tree_times(process.pid), time.perf_counter() - start, steps()
    finally:
        process.kill()
        process.wait()
    user = system = faults = 0.0
    for pid, (_, u, s, f) in after.items():
        if pid in before:
            user, system = user + u - before[pid][1], system + s - before[pid][2]
            faults += f - before[pid][3]
    done = last - first
    return {"s_per_step": seconds / done, "cpu_s_per_step": (user + system) / done,
            "kernel_share": system / (user + system), "faults_per_step": faults / done}


def in_memory_step(side: int, repeats: int) -> float:
    policy = build_policy("lfs_aug", side)
    policy.train()
    batch = {CAMERA: torch.rand(256, 3, 3, side, side), "action": torch.rand(256, 2) * 2 - 1}
    seconds, _ = compiled_steps(policy, [batch], repeats)
    return seconds


def evaluation_rows(root: Path, episodes: int) -> list[dict]:
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    from lfs_lerobot.dataset_meta import read_metadata
    from lfs_lerobot.envs.configuration_envs import LfsAdroitEnvConfig
    from lfs_lerobot.evaluation import Evaluator, env_for_policy

    env = read_metadata(root)["env"]
    rows = []
    with tempfile.TemporaryDirectory() as model:
        from lerobot.policies.factory import make_policy_config

        env_cfg = LfsAdroitEnvConfig(**{k: v for k, v in env.items() if k != "type"})
        config = make_policy_config("lfs_aug", device="cpu", push_to_hub=False, image_key="fixed")
        policy = make_policy(config, env_cfg=env_cfg)
        pre, post = make_pre_post_processors(config, dataset_stats=None)
        for part in (policy, pre, post):
            part.save_pretrained(model)
        for label, settings in (("every camera of the dataset (before)", env),
                                ("the policy's camera only (now)", env_for_policy(env, Path(model)))):
            with Evaluator(settings, episodes, seed=1000, device="cpu") as evaluator:
                evaluator.evaluate(Path(model))  # warm-up: the envs' renderers, oneDNN's kernels
                pid = os.getpid()
                before, start = tree_times(pid), time.perf_counter()
                info = evaluator.evaluate(Path(model))
                seconds, after = time.perf_counter() - start, tree_times(pid)
            used = [(after[p][1] - before[p][1], after[p][2] - before[p][2]) for p in after if p in before]
            user, system = sum(u for u, _ in used), sum(s for _, s in used)
            rows.append({"cameras": label, "rendered": settings["cameras"],
                         "episodes_per_min": 60 * episodes / seconds,
                         "kernel_share": system / (user + system),
                         "returns": [round(e["sum_reward"], 4) for e in info["per_episode"]]})
    return rows


def report(command: str, train: dict[str, list[dict]], memory: float, evaluation: list[dict]) -> str:
    lines = [f"Produced by `{command}`", "",
             "# The whole training loop and its kernel time; evaluation with the policy's camera only", "",
             f"Machine: {os.cpu_count()} cores, {cpu_model()}; torch {torch.__version__} "
             f"({torch.get_num_threads()} threads); every row measured in this one run, side by side; load "
             f"average at the end {os.getloadavg()[0]:.1f} (other jobs on the machine slow every row).", "",
             "## Training: `lerobot train`'s loop against the same step on a batch in memory", "",
             f"lfs_aug, batch 256, 84 px, frame stack 3, the ConvNet compiled; in memory: {memory:.3f} "
             "s/step. The loop: lerobot-train with 2 forked loader workers reading the frame cache; each "
             "figure over a window of steps after warm-up; CPU time of lerobot-train and its workers in that "
             "window; the median over the rounds (--rounds). The in-memory step runs in this process on "
             "glibc's default allocator, so it pays the page faults that `lerobot train`'s loop no longer "
             "does.", "",
             "| dataset | variant | s / step | vs in memory | CPU s / step | kernel share "
             "| page faults / step |",
             "|---|---|---|---|---|---|---|"]
    for dataset, rows in train.items():
        for row in rows:
            lines.append(f"| {dataset} | {row['variant']} | {row['s_per_step']:.3f} | "
                         f"{row['s_per_step'] / memory:.2f}x | {row['cpu_s_per_step']:.2f} | "
                         f"{row['kernel_share']:.0%} | {row['faults_per_step']:,.0f} |")
    lines += ["", "## Evaluation: pen, the protocol's evaluator (2 envs), the same seeds", "",
              "| cameras rendered | episodes / min | speed-up | kernel share | per-episode returns |",
              "|---|---|---|---|---|"]
    base = evaluation[0]["episodes_per_min"]
    for row in evaluation:
        lines.append(f"| {row['cameras']}: {', '.join(row['rendered'])} | {row['episodes_per_min']:.2f} | "
                     f"{row['episodes_per_min'] / base:.2f}x | {row['kernel_share']:.0%} | "
                     f"{', '.join(map(str, row['returns']))} |")
    same = evaluation[0]["returns"] == evaluation[1]["returns"]
    lines += ["", f"Per-episode returns {'identical' if same else 'DIFFER'} with the policy's camera only.",
              ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "results" / "train_loop.md")
    parser.add_argument("--pen-root", type=Path)
    parser.add_argument("--reacher-root", type=Path)
    parser.add_argument("--rounds", type=int, default=2, help="rounds of every variant (medians reported)")
    parser.add_argument("--quick", action="store_true", help="shorter windows (a smoke run, not a report)")
    args = parser.parse_args()
    warm, window, repeats, episodes = (3, 3, 2, 2) if args.quick else (12, 15, 8, 4)
    command = shlex.join(["python", "bench/train_loop.py", *sys.argv[1:]])
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        roots = {"adroit_pen (2 cameras)": ("adroit_pen", args.pen_root or collect("pen", tmp / "pen")),
                 "dmc_reacher_easy (1 camera)": ("dmc_reacher_easy",
                                                 args.reacher_root or collect("reacher", tmp / "reacher"))}
        # The variants interleave, round after round, so a slow minute on a shared machine does not
        # land on one of them only; each figure is the median over the rounds.
        samples: dict[tuple[str, str], list[dict]] = {}
        for round_ in range(args.rounds):
            for label, (dataset, root) in roots.items():
                variants = VARIANTS if "pen" in dataset else \
                    {k: v for k, v in VARIANTS.items() if "only" in k}  # one camera: nothing to leave out
                for n, (variant, env) in enumerate(variants.items()):
                    run = tmp / f"run-{dataset}-{n}-{round_}"
                    row = train_window(dataset, root, run, env, warm, window)
                    samples.setdefault((label, variant), []).append(row)
                    print(label, variant, json.dumps(row), flush=True)
        train: dict[str, list[dict]] = {}
        for (label, variant), rows in samples.items():
            median = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
            train.setdefault(label, []).append({"variant": variant, **median})
        memory = in_memory_step(84, repeats)
        evaluation = evaluation_rows(roots["adroit_pen (2 cameras)"][1], episodes)
    text = report(command, train, memory, evaluation)
    args.out.write_text(text)
    print(text)
    print(f"(written to {args.out}; {platform.node()})")


if __name__ == "__main__":
    main()
