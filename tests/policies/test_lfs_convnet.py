"""The paper's shallow ConvNet: shapes and exact parameter counts."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from lfs_lerobot.policies.lfs.modeling_lfs import ConvNetEncoder


def n_params(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def conv_bn_params(c_in: int, c_out: int) -> int:
    return (c_in * 3 * 3 + 1) * c_out + 2 * c_out  # Conv2d(3x3) weight + bias, BatchNorm2d weight + bias


def test_encoder_at_224_gives_32x7x7():
    encoder = ConvNetEncoder(224)
    assert encoder.out_dim == 32 * 7 * 7 == 1568
    assert encoder(torch.rand(2, 3, 224, 224)).shape == (2, 1568)
    convs = [m for m in encoder.modules() if isinstance(m, nn.Conv2d)]
    assert len(convs) == 5
    assert all(c.kernel_size == (3, 3) and c.stride == (2, 2) and c.padding == (1, 1) for c in convs)
    assert all(c.out_channels == 32 for c in convs)
    assert sum(isinstance(m, nn.BatchNorm2d) for m in encoder.modules()) == 5
    assert sum(isinstance(m, nn.ReLU) for m in encoder.modules()) == 5


def test_encoder_parameter_count():
    expected = conv_bn_params(3, 32) + 4 * conv_bn_params(32, 32)
    assert n_params(ConvNetEncoder(224)) == expected == 38_208


@pytest.mark.parametrize(("size", "side"), [(56, 2), (64, 2), (74, 3), (84, 3)])
def test_encoder_output_side(size, side):
    encoder = ConvNetEncoder(size)
    assert encoder.out_dim == 32 * side * side
    assert encoder(torch.rand(1, 3, size, size)).shape == (1, encoder.out_dim)
