"""Wall-time of LfS vs frozen pre-trained encoders (the paper's Table "wall-time"), side by side in one run:

    .venv/bin/python bench/pretrained_speed.py [--encoder r3m] [--image-size 256] [--batch-size 256]

Training, seconds per iteration at the given batch (forward, backward, Adam on a real LeRobot batch already
in memory) of lfs_aug, of the frozen encoder without the feature cache, and of the same encoder with it;
plus the LeRobot loader's time to make one such batch (decoding the whole stack, or with the cache only
the current frame; `--workers 0`: in one process, which lerobot-train's workers overlap with compute)
and the one-time cost of embedding the dataset. Inference: seconds per control step (select_action,
batch 1) of lfs and each frozen encoder. Encoders use random weights (same speed) unless
--encoder-weights is given.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")
REPO = "lfs/dmc_reacher_easy"


def make_dataset(root: Path, image_size: int, episodes: int, length: int) -> Path:
    from lfs_lerobot.collect import CollectionPlan, collect
    from lfs_lerobot.presets import load_preset

    preset = load_preset("dataset", "dmc_reacher_easy")
    env = {**preset["env"], "image_size": image_size, "episode_length": length}
    return collect(CollectionPlan("dmc_reacher_easy", env, preset["oracle"], episodes, root=root, workers=2))


def build(policy_type: str, meta, **overrides):
    from lerobot.policies.factory import make_policy, make_policy_config, make_pre_post_processors

    import lerobot_policy_lfs  # noqa: F401

    config = make_policy_config(policy_type, device="cpu", push_to_hub=False, **overrides)
    policy = make_policy(config, ds_meta=meta)
    preprocess, _ = make_pre_post_processors(config, dataset_stats=meta.stats)
    return policy, preprocess


def loader_batch(policy, preprocess, meta, batch_size: int, workers: int) -> tuple[dict, float]:
    """One batch as lerobot-train makes it (uint8 frames -> float, preprocessor), and its loading time."""
    from lerobot.datasets import LeRobotDataset
    from lerobot.datasets.factory import resolve_delta_timestamps

    deltas = resolve_delta_timestamps(policy.config, meta)
    dataset = LeRobotDataset(REPO, root=meta.root, delta_timestamps=deltas, return_uint8=True)
    loader = torch.utils.data.DataLoader(dataset, batch_size=batch_size, shuffle=True, num_workers=workers)
    start = time.perf_counter()
    batch = next(iter(loader))
    load_s = time.perf_counter() - start
    for key in meta.camera_keys:
        batch[key] = batch[key].float() / 255
    return preprocess(batch), load_s


def seconds_per_iteration(policy, batch: dict, iterations: int, warmup: bool = True) -> float:
    optimizer = torch.optim.Adam(policy.get_optim_params(), lr=1e-3)
    policy.train()

    def step() -> None:
        loss, _ = policy.forward(batch)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    if warmup:
        step()
    start = time.perf_counter()
    for _ in range(iterations):
        step()
    return (time.perf_counter() - start) / iterations


def seconds_per_control_step(policy, frame: torch.Tensor, steps: int) -> float:
    policy.eval()
    policy.reset()
    key = policy.camera_key
    for _ in range(3):
        policy.select_action({key: frame})
    times = []
    for _ in range(steps):
        start = time.perf_counter()
        policy.select_action({key: frame})
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--encoder", default="r3m", choices=["r3m", "pvr", "mvp"])
    parser.add_argument("--encoder-weights", help="a checkpoint in the published format (default: random)")
    parser.add_argument("--image-size", type=int, default=256)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--iterations", type=int, default=3, help="timed iterations (lfs_aug, cached)")
    parser.add_argument("--uncached-iterations", type=int, default=1)
    parser.add_argument("--latency-steps", type=int, default=10)
    parser.add_argument("--workers", type=int, default=0, help="loader workers for the batch timing (0: the "
                        "decoding cost of one batch in one process)")
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--length", type=int, default=150)
    parser.add_argument("--root", type=Path, help="an existing reacher dataset (default: collect one)")
    args = parser.parse_args()
    from lerobot.datasets import LeRobotDatasetMetadata

    weights = {"encoder_weights": args.encoder_weights} if args.encoder_weights else {"random_weights": True}
    rows, latency = [], []
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        root = args.root or make_dataset(Path(tmp) / "ds", args.image_size, args.episodes, args.length)
        print(f"dataset ready in {time.perf_counter() - start:.0f} s", flush=True)
        meta = LeRobotDatasetMetadata(REPO, root=root)
        b = args.batch_size

        policy, pre = build("lfs_aug", meta)
        batch, load_s = loader_batch(policy, pre, meta, b, args.workers)
        rows.append(("lfs_aug", seconds_per_iteration(policy, batch, args.iterations), load_s))

        policy, pre = build(args.encoder, meta, feature_cache=False, **weights)
        batch, load_s = loader_batch(policy, pre, meta, b, args.workers)
        rows.append((f"{args.encoder} frozen, no cache",
                     seconds_per_iteration(policy, batch, args.uncached_iterations, warmup=False), load_s))

        policy, pre = build(args.encoder, meta, feature_cache_dir=str(Path(tmp) / "cache"), **weights)
        batch, load_s = loader_batch(policy, pre, meta, b, args.workers)
        start = time.perf_counter()
        policy.feature_cache()
        embed_s = time.perf_counter() - start
        cached_s = seconds_per_iteration(policy, batch, args.iterations)
        rows.append((f"{args.encoder} frozen, feature cache", cached_s, load_s))

        frame = torch.rand(1, 3, args.image_size, args.image_size)
        for name in ("lfs", "r3m", "pvr", "mvp"):
            extra = {} if name == "lfs" else {"random_weights": True}
            policy, _ = build(name, meta, **extra)
            latency.append((name, seconds_per_control_step(policy, frame, args.latency_steps)))

    print(f"\nTraining, batch {b}, {args.image_size} px frames, stack {policy.config.n_obs_steps}, "
          f"{torch.get_num_threads()} torch threads, load average {os.getloadavg()[0]:.1f}; encoder weights: "
          f"{args.encoder_weights or 'random (same speed)'}")
    print(f"{'policy':<28} {'s/iter':>8} {'speed vs lfs_aug':>17} {'loader s/batch':>15}")
    for name, seconds, load_s in rows:
        print(f"{name:<28} {seconds:>8.3f} {rows[0][1] / seconds:>16.2f}x {load_s:>15.2f}")
    print(f"one-time: embedding {meta.total_frames} frames into the cache took {embed_s:.1f} s")
    print("\nInference, select_action at batch 1 (one new frame per control step)")
    print(f"{'policy':<28} {'s/step':>8}")
    for name, seconds in latency:
        print(f"{name:<28} {seconds:>8.4f}")


if __name__ == "__main__":
    main()
