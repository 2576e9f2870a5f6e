"""Flare fusion on known inputs: concat(e1 - e0, ..., e[T-1] - e[T-2], e[T-1])."""

from __future__ import annotations

import torch

from lfs_lerobot.policies.flare import flare_fuse


def test_flare_known_values_t3():
    features = torch.tensor([[[1.0, 2.0], [4.0, 6.0], [9.0, 10.0]]])  # (B=1, T=3, D=2), oldest first
    assert torch.equal(flare_fuse(features), torch.tensor([[3.0, 4.0, 5.0, 4.0, 9.0, 10.0]]))


def test_flare_batch_and_other_lengths():
    features = torch.arange(2 * 4 * 3, dtype=torch.float32).view(2, 4, 3)
    fused = flare_fuse(features)
    assert fused.shape == (2, 4 * 3)
    assert torch.equal(fused[:, :9], torch.full((2, 9), 3.0))  # consecutive frames differ by 3
    assert torch.equal(fused[:, 9:], features[:, -1])
    assert torch.equal(flare_fuse(features[:, :1]), features[:, 0])  # T=1: the latest feature only


def test_flare_repeated_first_frame_gives_zero_differences():
    e = torch.randn(3, 5)
    fused = flare_fuse(e[:, None].expand(3, 3, 5))
    assert torch.equal(fused[:, :10], torch.zeros(3, 10))
    assert torch.equal(fused[:, 10:], e)
