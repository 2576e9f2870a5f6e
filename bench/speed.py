"""The speed report, every figure measured side by side in one run, written to docs/results/speed.md:

    .venv/bin/python bench/speed.py [--out docs/results/speed.md] [--quick]

1. The lfs_aug training step (batch 256, frame stack 3) at 84 and 256 px: seconds per iteration and
   achieved GFLOP/s (multiply-adds counted from the layer shapes), for the default path and the plain
   one (pad-and-shift copy, then center crop, default memory layout), beside the machine's dense fp32
   matmul GFLOP/s with the same threads.
2. LeRobot's data loader (lerobot-train's settings) against batches already in memory, at 84 px, with
   the decoded-frame cache and without it (seeking in the video, as LeRobot does by default).
3. Evaluation episodes per minute: one env at a time against envs across the cores (the protocol's
   evaluator), same seeds.
4. Rendering frames per second per task, `render_quality` default and fast, 84 px (and 256 default).
5. Inference milliseconds per control step (select_action, batch 1) of lfs and a frozen ResNet-50.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")

CAMERA = "observation.images.fixed"
SECTIONS = ("train", "loader", "eval", "render", "inference")
# The paper's Table 5 (one GPU; LfS(+aug)): seconds per training iteration and per inference episode.
PAPER_TABLE5 = {"train_s_adroit": 0.263, "train_s_dmc": 0.270, "infer_episode_s_adroit": 1.61,
                "infer_episode_s_dmc": 3.81}


def conv_flops(side: int, layers: int = 5, filters: int = 32, channels: int = 3) -> float:
    """Forward FLOPs (2 x multiply-adds) of the ConvNet on one side x side frame."""
    total, c_in = 0.0, channels
    for _ in range(layers):
        side = (side + 1) // 2  # 3x3, stride 2, padding 1
        total += 2 * side * side * filters * 9 * c_in
        c_in = filters
    return total


def step_flops(policy, batch_size: int) -> float:
    """FLOPs of one training iteration: forward of every frame and the head, backward ~ twice that."""
    frames = batch_size * policy.config.n_obs_steps
    head = sum(2 * m.in_features * m.out_features for m in policy.head if isinstance(m, torch.nn.Linear))
    return 3 * (frames * conv_flops(policy.crop_size) + batch_size * head)


def build_policy(policy_type: str, side: int, **overrides):
    from lerobot.policies.factory import make_policy, make_policy_config
    from lerobot.utils.constants import ACTION

    import lerobot_policy_lfs  # noqa: F401

    names = ["height", "width", "channels"]
    features = {CAMERA: {"dtype": "video", "shape": (side, side, 3), "names": names},
                ACTION: {"dtype": "float32", "shape": (2,), "names": None}}
    config = make_policy_config(policy_type, device="cpu", push_to_hub=False, **overrides)
    return make_policy(config, ds_meta=SimpleNamespace(features=features, stats=None))


def plain_loss(policy, batch):
    """The training loss as written before the fast path: pad-and-shift copy, crop, default layout."""
    from lfs_lerobot.policies.augment import center_crop, random_shift
    from lfs_lerobot.policies.frame_stack.modeling_frame_stack import flare_fuse

    frames = center_crop(random_shift(batch[CAMERA], policy.shift_pad), policy.crop_size).contiguous()
    b, t = frames.shape[:2]
    pred = policy.head(flare_fuse(policy.encoder(frames.flatten(0, 1)).view(b, t, -1)))
    return ((pred - batch["action"]) ** 2).mean()


def time_steps(loss_fn, policy, batches, repeats: int, bf16: bool = False) -> float:
    """Median seconds per iteration; bf16 runs the forward under CPU autocast, as LeRobot's
    `--policy.use_amp=true` does through Accelerate (bf16 mixed precision)."""
    optimizer = torch.optim.Adam(policy.parameters(), lr=1e-3)
    times = []
    for i in range(repeats + 1):
        start = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            loss = loss_fn(policy, batches[i % len(batches)])
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        times.append(time.perf_counter() - start)
    return statistics.median(times[1:])  # the first one warms oneDNN's kernels up


def compiled_steps(policy, batches, repeats: int) -> tuple[float, float]:
    """The step with `compile_encoder` (what `lerobot train` runs for long runs), same weights: median
    seconds per iteration, and the first iteration's seconds (the one-time compile)."""
    compiled = build_policy("lfs_aug", policy.side, compile_encoder=True)
    compiled.load_state_dict(policy.state_dict())
    compiled.train()
    start = time.perf_counter()
    compiled(batches[0])[0].backward()
    first = time.perf_counter() - start
    return time_steps(lambda p, b: p(b)[0], compiled, batches, repeats), first


def matmul_gflops(n: int = 2048, repeats: int = 5, dtype: torch.dtype = torch.float32) -> float:
    a, b = torch.randn(n, n, dtype=dtype), torch.randn(n, n, dtype=dtype)
    a @ b
    start = time.perf_counter()
    for _ in range(repeats):
        a @ b
    return 2 * n**3 * repeats / (time.perf_counter() - start) / 1e9


def training_rows(sides: list[int], batch_size: int, repeats: int) -> list[dict]:
    rows = []
    for side in sides:
        policy = build_policy("lfs_aug", side)
        policy.train()
        g = torch.Generator().manual_seed(0)
        batches = [{CAMERA: torch.rand(batch_size, 3, 3, side, side, generator=g),
                    "action": torch.rand(batch_size, 2, generator=g)} for _ in range(2)]
        flops = step_flops(policy, batch_size)
        matmul_before = matmul_gflops()
        fast = time_steps(lambda p, b: p(b)[0], policy, batches, repeats)
        plain = time_steps(plain_loss, policy, batches, repeats)
        bf16 = time_steps(lambda p, b: p(b)[0], policy, batches, repeats, bf16=True)
        compiled, compile_s = compiled_steps(policy, batches, repeats)
        matmul = (matmul_before + matmul_gflops()) / 2
        rows.append({"side": side, "crop": policy.crop_size, "gflop": flops / 1e9, "fast_s": fast,
                     "plain_s": plain, "matmul": matmul,
                     "fast_gflops": flops / fast / 1e9, "plain_gflops": flops / plain / 1e9,
                     "bf16_s": bf16, "bf16_gflops": flops / bf16 / 1e9,
                     "compiled_s": compiled, "compile_s": compile_s,
                     "compiled_gflops": flops / compiled / 1e9,
                     "matmul_bf16": matmul_gflops(dtype=torch.bfloat16),
                     "profile": step_profile(policy, batches[0])})
    return rows


def conv_bound_gflops(crop: int, frames: int, filters: int, repeats: int) -> float:
    """GFLOP/s of the ConvNet's five convolutions alone (no batch norm, no ReLU), forward and backward,
    channels-last fp32 as in the default step: the ceiling the convolution library sets for these shapes."""
    layers = [torch.nn.Conv2d(3 if i == 0 else filters, filters, 3, stride=2, padding=1) for i in range(5)]
    net = torch.nn.Sequential(*layers).to(memory_format=torch.channels_last)
    x = torch.rand(frames, 3, crop, crop).contiguous(memory_format=torch.channels_last)
    times = []
    for _ in range(repeats + 1):
        start = time.perf_counter()
        net(x).sum().backward()
        times.append(time.perf_counter() - start)
    return 3 * frames * conv_flops(crop, filters=filters) / statistics.median(times[1:]) / 1e9


def bound_rows(train: list[dict], batch_size: int, repeats: int) -> list[dict]:
    """For each trained frame size: the convolutions alone at the policy's 32 filters (same frames) and
    at 128 filters (an eighth of the frames: a rate, so fewer frames only shorten the wait), beside matmul."""
    rows = []
    for r in train:
        frames = batch_size * 3
        rows.append({"side": r["side"], "matmul": matmul_gflops(),
                     "conv32": conv_bound_gflops(r["crop"], frames, 32, repeats),
                     "conv128": conv_bound_gflops(r["crop"], frames // 8, 128, repeats)})
    return rows


def step_profile(policy, batch) -> dict[str, float]:
    """Share of one default fp32 iteration's CPU time per kind of operator (torch.profiler)."""
    from torch.profiler import ProfilerActivity, profile

    optimizer = torch.optim.Adam(policy.parameters(), lr=1e-3)
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        loss = policy(batch)[0]
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    kinds = {"convolution": ("convolution",), "batch norm": ("batch_norm",),
             "ReLU": ("threshold", "clamp_min"), "copies (shift, crop, layout)": ("copy_",)}
    events = prof.key_averages()
    total = sum(e.self_cpu_time_total for e in events)
    shares = {kind: sum(e.self_cpu_time_total for e in events if any(n in e.key for n in names)) / total
              for kind, names in kinds.items()}
    shares["other"] = 1 - sum(shares.values())
    return shares


def make_dataset(root: Path, side: int, episodes: int, length: int) -> Path:
    from lfs_lerobot.collect import CollectionPlan, collect
    from lfs_lerobot.presets import load_preset

    preset = load_preset("dataset", "dmc_reacher_easy")
    env = {**preset["env"], "image_size": side, "episode_length": length, "render_quality": "fast"}
    return collect(CollectionPlan("dmc_reacher_easy", env, preset["oracle"], episodes, root=root, workers=2))


def loader_rows(root: Path, batch_size: int, iterations: int, rounds: int) -> list[dict]:
    """lerobot-train's feed (LeRobotDataset, DataLoader with its workers) into the fast step, with
    and without the frame cache, against the same step on batches in memory: the median over
    `rounds` of `iterations` steps per feed."""
    from lerobot.datasets import LeRobotDataset, LeRobotDatasetMetadata
    from lerobot.datasets.factory import resolve_delta_timestamps

    from lfs_lerobot import frame_cache
    from lfs_lerobot.cli.train import TrainingConfig

    workers = TrainingConfig().num_workers
    meta = LeRobotDatasetMetadata("lfs/dmc_reacher_easy", root=root)
    policy = build_policy("lfs_aug", meta.features[CAMERA]["shape"][0])
    policy.train()
    optimizer = torch.optim.Adam(policy.parameters(), lr=1e-3)
    deltas = resolve_delta_timestamps(policy.config, meta)

    def as_float(frames: torch.Tensor) -> torch.Tensor:
        """The loader's uint8 frames as floats in [0, 1], as lerobot-train turns them before its step."""
        return frames.to(dtype=torch.float32) / 255.0 if frames.dtype == torch.uint8 else frames

    def step(batch):
        loss, _ = policy({CAMERA: as_float(batch[CAMERA]), "action": batch["action"]})
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    def timed(batches) -> float:
        step(next(batches))
        start = time.perf_counter()
        for _ in range(iterations):
            step(next(batches))
        return (time.perf_counter() - start) / iterations

    def loader(context: str, workers: int):
        # lerobot-train's dataset: frames stay uint8 through the workers (its factory's return_uint8)
        dataset = LeRobotDataset("lfs/dmc_reacher_easy", root=root, delta_timestamps=deltas,
                                 return_uint8=True)
        data = torch.utils.data.DataLoader(dataset, batch_size=batch_size, shuffle=True, num_workers=workers,
                                           drop_last=True, multiprocessing_context=context,
                                           persistent_workers=True, prefetch_factor=2)
        while True:
            yield from data

    # lerobot train's loader (frame cache, its default workers), the same with another worker count,
    # and LeRobot's own reads (no frame cache; spawn, LeRobot's default start method). Each loader's
    # workers start with the cache switch as it was set then; the rounds interleave the feeds so a
    # slow minute on a shared machine does not land on one of them only.
    other = 1 if workers > 1 else 2
    feeds = {}
    for cached, n in ((True, workers), (True, other), (False, workers)):
        if cached:
            frame_cache.enable()
        else:
            frame_cache.disable()
        label = "frame cache and column tables" if cached else "its own reads (video seeking, Arrow rows)"
        label = f"LeRobot loader, {label}, {n} worker{'s' if n > 1 else ''}" + \
            (" (lerobot train's default)" if cached and n == workers else "")
        feeds[label] = loader("fork" if cached else "spawn", n)
        next(feeds[label])  # its workers start now
    frame_cache.disable()
    default = next(iter(feeds.values()))
    in_memory_batch = next(default)
    in_memory_batch[CAMERA] = as_float(in_memory_batch[CAMERA])
    feeds["batches in memory"] = iter(lambda: in_memory_batch, None)
    times: dict[str, list[float]] = {label: [] for label in feeds}
    for _ in range(rounds):
        for label, batches in feeds.items():
            times[label].append(timed(batches))
    rows = [{"feed": label, "s": statistics.median(seconds)} for label, seconds in times.items()]
    # The default loader's own cost: batches fetched with no step to overlap them with.
    for _ in range(2 * workers):  # what its workers had queued (prefetch_factor 2 each)
        next(default)
    fetched = max(iterations, 16)
    start = time.perf_counter()
    for _ in range(fetched):
        next(default)
    rows.insert(1, {"feed": "(the same loader alone, no training step: its cost per batch)",
                    "s": (time.perf_counter() - start) / fetched, "alone": True})
    return rows


def eval_rows(episodes: int, length: int) -> list[dict]:
    from lerobot.policies.factory import make_pre_post_processors

    from lfs_lerobot.envs.configuration_envs import LfsDmcEnvConfig
    from lfs_lerobot.evaluation import Evaluator

    env = {"type": "lfs_dmc", "task": "walker_stand", "cameras": ["side"], "image_size": 84,
           "episode_length": length, "render_quality": "fast"}
    with tempfile.TemporaryDirectory() as tmp:
        env_cfg = LfsDmcEnvConfig(**{k: v for k, v in env.items() if k != "type"})
        from lerobot.policies.factory import make_policy, make_policy_config

        config = make_policy_config("lfs_aug", device="cpu", push_to_hub=False)
        policy = make_policy(config, env_cfg=env_cfg)
        pre, post = make_pre_post_processors(config, dataset_stats=None)
        for part in (policy, pre, post):
            part.save_pretrained(tmp)
        rows = []
        cores = os.cpu_count() or 1
        # Sequential as before (one env, every core's torch thread), then the evaluator's defaults.
        for batch_size, threads in ((1, torch.get_num_threads()), (1, None), (cores, None)):
            with Evaluator(env, episodes, seed=1000, batch_size=batch_size, device="cpu",
                           torch_threads=threads) as evaluator:
                start = time.perf_counter()
                info = evaluator.evaluate(Path(tmp))
                seconds = time.perf_counter() - start
            rows.append({"envs": batch_size, "torch_threads": evaluator.torch_threads,
                         "episodes_per_min": 60 * episodes / seconds,
                         "returns": [round(e["sum_reward"], 3) for e in info["per_episode"]]})
    return rows


def env_steps_per_s(seconds: float) -> float:
    """Steps per second of the evaluation's env alone (zero actions, one frame rendered per step)."""
    import numpy as np

    from lfs_lerobot.envs.dmc import DmcEnv

    env = DmcEnv("walker_stand", ("side",), 84, render_quality="fast")
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, np.float32)
    env.step(action)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        env.step(action)
        steps += 1
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def env_scaling(seconds: float) -> dict:
    """The env alone in one worker process, then one per core at once: how far the simulator and its
    renderer scale across the cores with no policy and no rollout loop in between."""
    import multiprocessing

    cores = os.cpu_count() or 1
    context = multiprocessing.get_context("spawn")
    with context.Pool(1) as pool:
        one = pool.apply(env_steps_per_s, (seconds,))
    with context.Pool(cores) as pool:
        every = sum(pool.map(env_steps_per_s, [seconds] * cores))
    return {"one": one, "every": every, "cores": cores}


def render_rows(frames: int) -> list[dict]:
    from lfs_lerobot.envs.adroit import AdroitEnv
    from lfs_lerobot.envs.dmc import DmcEnv

    tasks = [("adroit pen", lambda q, s: AdroitEnv("pen", ("fixed",), s, render_quality=q)),
             ("adroit relocate", lambda q, s: AdroitEnv("relocate", ("fixed",), s, render_quality=q)),
             ("dmc reacher_easy", lambda q, s: DmcEnv("reacher_easy", ("fixed",), s, render_quality=q)),
             ("dmc walker_stand", lambda q, s: DmcEnv("walker_stand", ("side",), s, render_quality=q)),
             ("dmc cheetah_run", lambda q, s: DmcEnv("cheetah_run", ("side",), s, render_quality=q)),
             ("dmc finger_spin", lambda q, s: DmcEnv("finger_spin", ("cam0",), s, render_quality=q))]
    rows = []
    for name, make in tasks:
        row = {"task": name}
        for label, quality, side in (("256 default", "default", 256), ("84 default", "default", 84),
                                     ("84 fast", "fast", 84)):
            env = make(quality, side)
            env.reset(seed=0)
            env.render_cameras()
            start = time.perf_counter()
            for _ in range(frames):
                env.render_cameras()
            row[label] = frames / (time.perf_counter() - start)
            env.close()
        rows.append(row)
    return rows


def inference_rows(steps: int) -> list[dict]:
    rows = []
    for name, policy_type, overrides in (("lfs_aug (ConvNet)", "lfs_aug", {}),
                                         ("r3m frozen (ResNet-50)", "r3m", {"random_weights": True})):
        for side in (84, 256):
            policy = build_policy(policy_type, side, **overrides)
            policy.eval()
            policy.reset()
            frame = {CAMERA: torch.rand(1, 3, side, side)}
            policy.select_action(frame)
            start = time.perf_counter()
            for _ in range(steps):
                policy.select_action(frame)
            rows.append({"policy": name, "side": side, "ms": 1000 * (time.perf_counter() - start) / steps})
    return rows


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def train_section(train, batch_size: int, bound: list[dict] | None = None) -> list[str]:
    lines = [f"## Training step (lfs_aug, batch {batch_size}, frame stack 3)", "",
             "| frame | GFLOP / iteration | plain path s/it | default path s/it | speed-up | plain GFLOP/s "
             "| default GFLOP/s | fp32 matmul GFLOP/s | default / matmul | paper (GPU, different machine) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in train:
        lines.append(f"| {r['side']} px | {r['gflop']:.1f} | {r['plain_s']:.3f} | {r['fast_s']:.3f} | "
                     f"{r['plain_s'] / r['fast_s']:.2f}x | {r['plain_gflops']:.1f} | "
                     f"{r['fast_gflops']:.1f} | "
                     f"{r['matmul']:.1f} | {r['fast_gflops'] / r['matmul']:.0%} | "
                     f"{PAPER_TABLE5['train_s_dmc']} s/it (DMC), {PAPER_TABLE5['train_s_adroit']} (Adroit) |")
    lines += ["", "bf16 mixed precision (`--policy.use_amp=true`, LeRobot's own switch; CPU autocast "
              "to bf16, which this CPU runs on AMX), not the default because it changes the numerics:", "",
              "| frame | bf16 s/it | vs default fp32 | bf16 GFLOP/s | bf16 matmul GFLOP/s "
              "| bf16 / fp32 matmul |",
              "|---|---|---|---|---|---|"]
    lines += [f"| {r['side']} px | {r['bf16_s']:.3f} | {r['fast_s'] / r['bf16_s']:.2f}x | "
              f"{r['bf16_gflops']:.1f} | "
              f"{r['matmul_bf16']:.1f} | {r['bf16_gflops'] / r['matmul']:.0%} |" for r in train]
    lines += ["", "The ConvNet through torch.compile (`compile_encoder`; `lerobot train` turns it on for "
              "runs of at least 1000 steps, cli/train.py COMPILE_MIN_STEPS), fp32, same weights and batches:",
              "",
              "| frame | one-time compile s | compiled s/it | vs default | compiled GFLOP/s "
              "| compiled / matmul |",
              "|---|---|---|---|---|---|"]
    lines += [f"| {r['side']} px | {r['compile_s']:.0f} | {r['compiled_s']:.3f} | "
              f"{r['fast_s'] / r['compiled_s']:.2f}x | {r['compiled_gflops']:.1f} | "
              f"{r['compiled_gflops'] / r['matmul']:.0%} |" for r in train]
    kinds = list(train[-1]["profile"])
    lines += ["", "Where the default fp32 iteration's time goes (torch.profiler, self CPU time):", "",
              "| frame | " + " | ".join(kinds) + " |", "|---" * (len(kinds) + 1) + "|"]
    lines += [f"| {r['side']} px | " + " | ".join(f"{r['profile'][k]:.0%}" for k in kinds) + " |"
              for r in train]
    if bound:
        lines += ["", "What bounds the step: the same five convolutions alone (no batch norm, no ReLU; "
                  "forward and backward, channels-last fp32), at the policy's 32 filters and at 128, "
                  "measured right after the rows above:", "",
                  "| frame | convolutions alone, 32 filters GFLOP/s | / matmul | 128 filters GFLOP/s | "
                  "/ matmul | matmul GFLOP/s |", "|---|---|---|---|---|---|"]
        lines += [f"| {b['side']} px | {b['conv32']:.1f} | {b['conv32'] / b['matmul']:.0%} | "
                  f"{b['conv128']:.1f} | {b['conv128'] / b['matmul']:.0%} | {b['matmul']:.1f} |"
                  for b in bound]
        lines += ["", "With 32 channels a 3x3 convolution is a product of reduction depth 27 (first layer) "
                  "or 288 and width 32: too little work per byte moved for the matmul kernel's rate, "
                  "and batch norm and ReLU (profile above) only move bytes; the step's ceiling is the "
                  "32-filter row, not the matmul column."]
    lines += ["", "FLOPs: 2 x multiply-adds of the five 3x3 stride-2 convolutions (from the layer shapes, "
              "224 px crop at 256, 74 at 84) and the MLP head, times 3 for forward + backward. "
              "Matmul: a 2048 x 2048 fp32 product, same threads, measured before and after."]
    return lines


def loader_section(loader) -> list[str]:
    lines = ["## Data loader (84 px reacher, lerobot-train's loader) into the default step, batch 256", "",
             "| feed | s / iteration | vs batches in memory |", "|---|---|---|"]
    memory = loader[-1]["s"]
    alone = next((r["s"] for r in loader if r.get("alone")), None)
    lines += [f"| {r['feed']} | {r['s']:.3f} | {r['s'] / memory:.2f}x |" for r in loader]
    if alone is not None:
        lines += ["", f"What bounds it: the loader's workers and the training step share the same "
                  f"{os.cpu_count()} cores, so what the workers spend on a batch ({alone:.3f} s alone, "
                  f"{alone / memory:.0%} of a step) comes out of the step's time, and each worker that "
                  "wakes preempts one of the step's torch threads, which the other then waits for. "
                  "Each row is the median of interleaved rounds; single runs here spread by 10-20%. "
                  "lerobot-train also turns the loader's uint8 frames into floats in the training process."]
    return lines


def eval_section(evaluation, scaling: dict | None = None) -> list[str]:
    lines = ["## Evaluation (walker_stand, 84 px, fast rendering, untrained lfs_aug, same seeds)", "",
             "| envs | policy's torch threads | episodes / min | per-seed returns |", "|---|---|---|---|"]
    lines += [f"| {r['envs']} | {r['torch_threads']} | {r['episodes_per_min']:.1f} | {r['returns']} |"
              for r in evaluation]
    before, sequential, parallel = (r["episodes_per_min"] for r in evaluation)
    return lines + ["", f"Parallel (the default) / sequential as before: {parallel / before:.2f}x; "
                    f"parallel / sequential with the same thread rule: {parallel / sequential:.2f}x. The "
                    "first row is the evaluation before this change (one env, torch's default threads); "
                    "the evaluator now gives the policy the cores the envs leave free "
                    "(`evaluation.policy_threads`): torch's spinning threads competed with the renderer's.",
                    *(["", f"What bounds it: the env alone (same task and frames, zero actions, no policy) "
                       f"steps {scaling['one']:.0f}/s in one process and {scaling['every']:.0f}/s in "
                       f"{scaling['cores']} at once ({scaling['every'] / scaling['one']:.2f}x), so the "
                       "simulator and renderer scale across the cores; LeRobot's rollout is synchronous, "
                       "though: every step the envs wait for the policy's batched action (preprocessing, "
                       "ConvNet, postprocessing on one core) and the policy waits for the slowest env, "
                       "with a pipe round trip per env in between, so the policy's share of a step is "
                       "not overlapped."] if scaling else [])]


def render_section(render) -> list[str]:
    lines = ["## Rendering (frames per second, one camera)", "",
             "| task | 256 default | 84 default | 84 fast | fast / default at 84 |", "|---|---|---|---|---|"]
    return lines + [f"| {r['task']} | {r['256 default']:.1f} | {r['84 default']:.1f} | {r['84 fast']:.1f} | "
                    f"{r['84 fast'] / r['84 default']:.1f}x |" for r in render]


def inference_section(inference) -> list[str]:
    lines = ["## Inference (select_action, batch 1, CPU)", "",
             "| policy | frame | ms / control step | paper (GPU, s / episode) |", "|---|---|---|---|"]
    paper = (f"{PAPER_TABLE5['infer_episode_s_dmc']} (DMC), "
             f"{PAPER_TABLE5['infer_episode_s_adroit']} (Adroit), LfS")
    return lines + [f"| {r['policy']} | {r['side']} px | {r['ms']:.1f} | {paper} |" for r in inference]


def report(command: str, train, loader, evaluation, render, inference, batch_size: int,
           bound: list[dict] | None = None, scaling: dict | None = None) -> str:
    """The Markdown report of the sections measured (None: not measured in this run)."""
    lines = [f"Produced by `{command}`", "",
             "# Speed: training step, data loader, evaluation, rendering, inference", "",
             f"Machine: {os.cpu_count()} cores, {cpu_model()}; torch {torch.__version__} "
             f"({torch.get_num_threads()} threads); every row below measured in this one run, side by side; "
             f"load average at the end {os.getloadavg()[0]:.1f} (other jobs on the machine slow every row)."]
    sections = ((train, lambda rows: train_section(rows, batch_size, bound)), (loader, loader_section),
                (evaluation, lambda rows: eval_section(rows, scaling)), (render, render_section),
                (inference, inference_section))
    for rows, section in sections:
        if rows is not None:
            lines += ["", *section(rows)]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/results/speed.md"))
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run, not a report)")
    parser.add_argument("--sections", default=",".join(SECTIONS),
                        help=f"comma-separated subset of {','.join(SECTIONS)} (default: all)")
    args = parser.parse_args()
    sections = args.sections.split(",")
    if unknown := set(sections) - set(SECTIONS):
        parser.error(f"unknown sections {sorted(unknown)}; choose from {','.join(SECTIONS)}")
    repeats = 2 if args.quick else 5
    batch_size = 256
    train = loader = evaluation = render = inference = bound = scaling = None
    if "train" in sections:
        train = training_rows([84, 256], batch_size, repeats)
        bound = bound_rows(train, batch_size, repeats)
        print(train, bound, flush=True)
    if "loader" in sections:
        with tempfile.TemporaryDirectory() as tmp:
            os.environ["HF_LEROBOT_HOME"] = str(Path(tmp) / "home")  # a cold frame cache
            root = make_dataset(Path(tmp) / "ds", 84, episodes=6 if args.quick else 20, length=100)
            loader = loader_rows(root, batch_size, 2 if args.quick else 16, rounds=1 if args.quick else 3)
        print(loader, flush=True)
    if "eval" in sections:
        evaluation = eval_rows(episodes=4 if args.quick else 8, length=50 if args.quick else 200)
        scaling = env_scaling(2 if args.quick else 8)
        print(evaluation, scaling, flush=True)
    if "render" in sections:
        render = render_rows(10 if args.quick else 50)
        print(render, flush=True)
    if "inference" in sections:
        inference = inference_rows(10 if args.quick else 50)
    command = "python bench/speed.py" + (" --quick" if args.quick else "") + \
        (f" --sections {args.sections}" if sections != list(SECTIONS) else "") + \
        (f" --out {args.out}" if args.out != Path("docs/results/speed.md") else "")
    text = report(command, train, loader, evaluation, render, inference, batch_size, bound, scaling)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
