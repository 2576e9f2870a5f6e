"""An encoder's input pipeline, on the policy's frames in [0, 1]: resize the short side -> center crop ->
mean/std. Each encoder's sizes, statistics and interpolation come from its own config (spec.Preprocessing)."""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
INTERPOLATIONS = ("bilinear", "bicubic")


class Preprocess(nn.Module):
    """(N, 3, H, W) in [0, 1] -> resize the short side to `resize` (antialiased, as torchvision's Resize)
    -> center crop `crop` -> (x - mean) / std."""

    def __init__(self, resize: int, crop: int, mean=IMAGENET_MEAN, std=IMAGENET_STD,
                 interpolation: str = "bilinear"):
        super().__init__()
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation {interpolation!r}: valid are {', '.join(INTERPOLATIONS)}.")
        if crop > resize:
            raise ValueError(f"crop {crop} exceeds resize {resize}.")
        self.resize, self.crop, self.interpolation = resize, crop, interpolation
        self.mean_values = tuple(float(v) for v in mean)
        self.std_values = tuple(float(v) for v in std)
        self.register_buffer("mean", torch.tensor(self.mean_values).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(self.std_values).view(1, 3, 1, 1), persistent=False)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        h, w = images.shape[-2:]
        if min(h, w) != self.resize:
            scale = self.resize / min(h, w)
            size = (round(h * scale), round(w * scale))
            images = F.interpolate(images, size=size, mode=self.interpolation, align_corners=False,
                                   antialias=True)
        h, w = images.shape[-2:]
        top, left = (h - self.crop) // 2, (w - self.crop) // 2
        images = images[..., top : top + self.crop, left : left + self.crop]
        return (images - self.mean) / self.std

    def identity(self) -> dict[str, Any]:
        return {"resize": self.resize, "crop": self.crop, "interpolation": f"{self.interpolation}-antialias",
                "mean": self.mean_values, "std": self.std_values}


class ImagenetPreprocess(Preprocess):
    """The built-in encoders' pipeline: resize 256 -> center crop 224 -> ImageNet mean/std, bilinear."""

    def __init__(self, resize: int = 256, crop: int = 224):
        super().__init__(resize, crop)
