"""The paper's shallow ConvNet, trained from scratch (appendix "Behavior Cloning").

5 x [Conv2d(3x3, stride 2, padding 1) -> BatchNorm2d -> ReLU], then Flatten.
"""

from __future__ import annotations

import torch
from torch import nn


class ConvNetEncoder(nn.Module):
    def __init__(self, image_size: int, num_layers: int = 5, num_filters: int = 32, in_channels: int = 3):
        super().__init__()
        layers: list[nn.Module] = []
        for i in range(num_layers):
            layers += [
                nn.Conv2d(in_channels if i == 0 else num_filters, num_filters, 3, stride=2, padding=1),
                nn.BatchNorm2d(num_filters),
                nn.ReLU(inplace=True),
            ]
        self.net = nn.Sequential(*layers, nn.Flatten())
        side = image_size
        for _ in range(num_layers):
            side = (side + 1) // 2  # (side + 2*1 - 3) // 2 + 1
        self.out_dim = num_filters * side * side

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """images: (N, 3, H, W) in [0, 1]; centred on 0 as in DrQ(-v2)."""
        return self.net(images - 0.5)
