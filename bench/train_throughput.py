"""LfS training throughput: LeRobot's data loader vs in-memory tensors, side by side in one run.

    .venv/bin/python bench/train_throughput.py [--policy lfs_aug] [--image-size 256] [--batch-size 256]

Collects a small reacher dataset at the given frame size (or uses --root), then times the same
training step (augmentation, encoder, Flare fusion, head, backward, Adam) fed (a) by a
`LeRobotDataset` with the policy's frame stack through a torch DataLoader, as `lerobot-train` does,
and (b) by tensors already in memory.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")


def make_dataset(root: Path, image_size: int, episodes: int, length: int) -> Path:
    from lfs_lerobot.collect import CollectionPlan, collect
    from lfs_lerobot.presets import load_preset

    preset = load_preset("dataset", "dmc_reacher_easy")
    env = {**preset["env"], "image_size": image_size, "episode_length": length}
    return collect(CollectionPlan("dmc_reacher_easy", env, preset["oracle"], episodes, root=root, workers=2))


def build(policy_type: str, root: Path, batch_size: int, workers: int):
    from lerobot.datasets import LeRobotDataset, LeRobotDatasetMetadata
    from lerobot.datasets.factory import resolve_delta_timestamps
    from lerobot.policies.factory import make_policy, make_policy_config, make_pre_post_processors

    import lerobot_policy_lfs  # noqa: F401

    meta = LeRobotDatasetMetadata("lfs/dmc_reacher_easy", root=root)
    config = make_policy_config(policy_type, device="cpu", push_to_hub=False)
    policy = make_policy(config, ds_meta=meta)
    preprocess, _ = make_pre_post_processors(config, dataset_stats=meta.stats)
    dataset = LeRobotDataset("lfs/dmc_reacher_easy", root=root,
                             delta_timestamps=resolve_delta_timestamps(config, meta))
    loader = torch.utils.data.DataLoader(dataset, batch_size=batch_size, shuffle=True, num_workers=workers,
                                         drop_last=True, persistent_workers=workers > 0)
    return policy, preprocess, loader, torch.optim.Adam(policy.parameters(), lr=1e-3)


def train_step(policy, optimizer, batch) -> None:
    loss, _ = policy.forward(batch)
    optimizer.zero_grad()
    loss.backward()
    optimizer.step()


def time_loader(policy, preprocess, loader, optimizer, iterations: int) -> float:
    batches = iter(loader)
    train_step(policy, optimizer, preprocess(next(batches)))  # warm-up (workers start, first decode)
    start = time.perf_counter()
    for _ in range(iterations):
        try:
            batch = next(batches)
        except StopIteration:
            batches = iter(loader)
            batch = next(batches)
        train_step(policy, optimizer, preprocess(batch))
    return (time.perf_counter() - start) / iterations


def time_in_memory(policy, preprocess, loader, optimizer, iterations: int) -> float:
    batch = preprocess(next(iter(loader)))  # one real batch, reused: no decoding in the timed loop
    keys = [k for k, v in batch.items() if isinstance(v, torch.Tensor)]
    batch = {k: batch[k].clone() for k in keys}
    train_step(policy, optimizer, batch)
    start = time.perf_counter()
    for _ in range(iterations):
        train_step(policy, optimizer, batch)
    return (time.perf_counter() - start) / iterations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="lfs_aug")
    parser.add_argument("--image-size", type=int, default=256)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--iterations", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--root", type=Path, help="an existing reacher dataset (default: collect one)")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        root = args.root or make_dataset(Path(tmp) / "ds", args.image_size, episodes=4, length=100)
        policy, preprocess, loader, optimizer = build(args.policy, root, args.batch_size, args.workers)
        policy.train()
        loader_s = time_loader(policy, preprocess, loader, optimizer, args.iterations)
        memory_s = time_in_memory(policy, preprocess, loader, optimizer, args.iterations)

    b = args.batch_size
    print(f"\n{args.policy}, batch {b}, {args.image_size} px, frame stack {policy.config.n_obs_steps}, "
          f"{torch.get_num_threads()} torch threads, {args.workers} loader workers")
    print(f"{'feed':<22} {'s/iter':>8} {'samples/s':>10}")
    print(f"{'LeRobot data loader':<22} {loader_s:>8.3f} {b / loader_s:>10.1f}")
    print(f"{'in-memory tensors':<22} {memory_s:>8.3f} {b / memory_s:>10.1f}")
    print(f"loader / in-memory time ratio: {loader_s / memory_s:.2f}")


if __name__ == "__main__":
    main()
