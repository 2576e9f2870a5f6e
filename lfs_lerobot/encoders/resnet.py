"""ResNet-50 encoders of R3M and PVR (torchvision's ResNet v1.5, whose parameter names the published
files use), and the key filters that turn each published file into their state dicts.

PVR's layer-3 / layer-4 variants append a compression BasicBlock (3x3 conv to 11 / 42 channels) and
flatten without pooling: 11x14x14 = 2156 and 42x7x7 = 2058 at 224 px; "fused" concatenates them with
conv5 (2048): 6262, as PVR's `moco_aug_uber_345`.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn
from torchvision.models import resnet50
from torchvision.models.resnet import BasicBlock

R3M_FORMAT = ("torch.save({'r3m': state_dict}) with keys 'module.convnet.<torchvision resnet50 key>' "
              "(plus 'module.lang_enc.*' / 'module.lang_rew.*', which are dropped)")
MOCO_FORMAT = ("MoCo checkpoint {'epoch', 'arch', 'state_dict', 'optimizer'} whose 'state_dict' has keys "
               "'module.encoder_q.<torchvision resnet50 key>' (encoder_k, queue and fc are dropped)")


def resnet50_trunk() -> nn.Module:
    """torchvision ResNet-50 without its classifier: (N, 3, H, W) -> (N, 2048) pooled conv5."""
    model = resnet50(weights=None)
    model.fc = nn.Identity()
    return model


def _compression(in_channels: int, channels: int) -> BasicBlock:
    down = nn.Sequential(nn.Conv2d(in_channels, channels, 3, 1, 1, bias=True), nn.BatchNorm2d(channels))
    return BasicBlock(in_channels, channels, stride=1, downsample=down)


def pvr_compressed(layer: int) -> nn.Module:
    """PVR's `moco_conv3_compressed` (layer=3) or `moco_conv4_compressed` (layer=4), same key layout."""
    model = resnet50(weights=None)
    if layer == 3:
        model.layer3 = nn.Sequential(model.layer3, _compression(1024, 11))
        model.layer4 = nn.Sequential()
    elif layer == 4:
        model.layer4 = nn.Sequential(model.layer4, _compression(2048, 42))
    else:
        raise ValueError(f"PVR compresses layer 3 or 4, not {layer}.")
    model.avgpool, model.fc = nn.Sequential(), nn.Sequential()  # flatten the compressed map as is
    return model


class FusedEncoder(nn.Module):
    """Concatenation of several encoders' features on the same input (PVR's UberModel, as a ModuleList)."""

    def __init__(self, parts: list[nn.Module]):
        super().__init__()
        self.parts = nn.ModuleList(parts)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return torch.cat([part(images) for part in self.parts], dim=1)


def _prefixed(state: dict[str, Any], prefix: str, drop: tuple[str, ...] = ()) -> dict[str, torch.Tensor]:
    return {k.removeprefix(prefix): v for k, v in state.items()
            if k.startswith(prefix) and not k.removeprefix(prefix).startswith(drop)}


def r3m_state_dict(checkpoint: dict[str, Any]) -> dict[str, torch.Tensor]:
    """R3M's released `model.pt`: the ResNet under `module.convnet.`, language heads dropped."""
    return _prefixed(checkpoint["r3m"], "module.convnet.")


def moco_state_dict(checkpoint: dict[str, Any], layer: int = 5) -> dict[str, torch.Tensor]:
    """PVR's MoCo files: the query encoder without its fc head (as PVR's `moco_conv5` / `_compressed`);
    the l3 / l4 files also carry a module at index 2 of the compressed layer, dropped as PVR does."""
    drop = {5: ("fc.",), 4: ("fc.", "layer4.2."), 3: ("fc.", "layer3.2.", "layer4.")}[layer]
    return _prefixed(checkpoint["state_dict"], "module.encoder_q.", drop)
