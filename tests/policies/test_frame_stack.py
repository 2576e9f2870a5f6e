"""The frame-stack base: Flare fusion on known inputs, concat(e1 - e0, ..., e[T-1] - e[T-2], e[T-1]), and the
MLP head's structure and exact parameter count."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from lfs_lerobot.policies.frame_stack.modeling_frame_stack import flare_fuse, mlp_head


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


def n_params(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def linear_params(d_in: int, d_out: int) -> int:
    return (d_in + 1) * d_out


@pytest.mark.parametrize("action_dim", [1, 6, 24])
def test_head_structure_and_parameter_count(action_dim):
    head = mlp_head(3 * 1568, 256, 3, action_dim)
    kinds = [type(m) for m in head]
    assert kinds == [nn.Linear, nn.ReLU] * 3 + [nn.Linear]
    assert [(m.in_features, m.out_features) for m in head if isinstance(m, nn.Linear)] == [
        (4704, 256), (256, 256), (256, 256), (256, action_dim)]
    expected = linear_params(3 * 1568, 256) + 2 * linear_params(256, 256) + linear_params(256, action_dim)
    assert n_params(head) == expected
    assert head(torch.rand(2, 4704)).shape == (2, action_dim)
