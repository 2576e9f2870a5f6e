"""The frozen / finetuned pre-trained encoders (R3M, PVR, MVP): where their published weights are, their
licenses, and the shared preprocessing (resize 256 -> center crop 224 -> ImageNet mean/std)."""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from lfs_lerobot.encoders.resnet import (
    MOCO_FORMAT,
    R3M_FORMAT,
    FusedEncoder,
    moco_state_dict,
    pvr_compressed,
    r3m_state_dict,
    resnet50_trunk,
)
from lfs_lerobot.encoders.vit import MAE_FORMAT, mae_state_dict, mvp_vit_s16
from lfs_lerobot.encoders.weights import download, load_weights
from lfs_lerobot.paths import encoder_weights_dir

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
PVR_RELEASE = "https://github.com/sparisi/pvr_habitat/releases/download/models/"


@dataclass(frozen=True)
class Part:
    """One network and the published file it loads."""

    build: Callable[[], nn.Module]
    extract: Callable[[Any], dict[str, torch.Tensor]]
    expected: str  # the published format, for error messages
    filename: str
    url: str
    sha256: str | None = None  # no publisher gives one; a known hash is checked after download


@dataclass(frozen=True)
class EncoderSpec:
    license: str
    parts: tuple[Part, ...]


_R3M = Part(resnet50_trunk, r3m_state_dict, R3M_FORMAT, "r3m_50.pt",
            "https://pytorch.s3.amazonaws.com/models/rl/r3m/r3m_50.pt")  # TorchRL's mirror of the Drive file
_PVR5 = Part(resnet50_trunk, moco_state_dict, f"PVR conv5: {MOCO_FORMAT}", "moco_aug.pth.tar",
             PVR_RELEASE + "moco_aug.pth.tar")
# The l3 / l4 file names follow PVR's loader code; the release's asset list is not confirmed.
_PVR3 = Part(lambda: pvr_compressed(3), lambda c: moco_state_dict(c, 3),
             f"PVR layer-3 compressed (layer3.0.* + layer3.1.*): {MOCO_FORMAT}", "moco_aug_l3.pth",
             PVR_RELEASE + "moco_aug_l3.pth")
_PVR4 = Part(lambda: pvr_compressed(4), lambda c: moco_state_dict(c, 4),
             f"PVR layer-4 compressed (layer4.0.* + layer4.1.*): {MOCO_FORMAT}", "moco_aug_l4.pth",
             PVR_RELEASE + "moco_aug_l4.pth")
# Box link from ir413/mvp's model zoo; reported dead since 2024 (ir413/mvp#18): pass the file by hand.
_MVP = Part(mvp_vit_s16, mae_state_dict, MAE_FORMAT, "mae_pretrain_hoi_vit_small.pth",
            "https://berkeley.box.com/shared/static/m93ynem558jo8vltlads5rcmnahgsyzr.pth")

_PVR_LICENSE = "PVR (sparisi/pvr_habitat, MoCo-v2): CC BY-NC 4.0, non-commercial use only."
ENCODERS = {
    "r3m": EncoderSpec("R3M (facebookresearch/r3m): MIT license.", (_R3M,)),
    "pvr": EncoderSpec(_PVR_LICENSE, (_PVR5,)),
    "pvr_fused": EncoderSpec(_PVR_LICENSE, (_PVR3, _PVR4, _PVR5)),
    "mvp": EncoderSpec("MVP (ir413/mvp, MAE ViT-S): no license published (MAE is CC BY-NC 4.0); "
                       "non-commercial research use only.", (_MVP,)),
}
_LICENSES_SHOWN: set[str] = set()


def weight_files(name: str, weights: str | None) -> list[Path]:
    """Local files for each part: `weights` is the file (or, for several parts, a folder of the published
    file names); None downloads the published files into $HF_LEROBOT_HOME/lfs/encoder_weights/."""
    parts = ENCODERS[name].parts
    if weights is None:
        return [download(p.url, encoder_weights_dir() / p.filename, p.sha256) for p in parts]
    path = Path(weights).expanduser()
    if path.is_dir():
        files = [path / p.filename for p in parts]
    elif len(parts) == 1:
        files = [path]
    else:
        raise FileNotFoundError(f"encoder_weights for {name} must be a folder holding "
                                f"{', '.join(p.filename for p in parts)}; got {weights}.")
    for file in files:
        if not file.is_file():
            raise FileNotFoundError(f"encoder_weights: {file} does not exist (the {name} checkpoint).")
    return files


def show_license(name: str) -> None:
    if name not in _LICENSES_SHOWN:
        _LICENSES_SHOWN.add(name)
        print(f"[lfs_lerobot] encoder {name}: {ENCODERS[name].license}", file=sys.stderr, flush=True)


def build_backbone(name: str, weights: str | None, load: bool = True) -> nn.Module:
    """The encoder network; `load=False` leaves it randomly initialised (random_weights, or a checkpoint
    of the whole policy about to overwrite it)."""
    spec = ENCODERS[name]
    show_license(name)
    nets = [part.build() for part in spec.parts]
    if load:
        for net, part, file in zip(nets, spec.parts, weight_files(name, weights), strict=True):
            load_weights(net, file, part.extract, part.expected)
            logging.info("Loaded %s weights from %s", name, file)
    return nets[0] if len(nets) == 1 else FusedEncoder(nets)


class ImagenetPreprocess(nn.Module):
    """(N, 3, H, W) in [0, 1] -> resize the short side to `resize` (bilinear, antialiased, as torchvision's
    Resize) -> center crop `crop` -> ImageNet mean/std."""

    def __init__(self, resize: int = 256, crop: int = 224):
        super().__init__()
        self.resize, self.crop = resize, crop
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        h, w = images.shape[-2:]
        if min(h, w) != self.resize:
            scale = self.resize / min(h, w)
            size = (round(h * scale), round(w * scale))
            images = F.interpolate(images, size=size, mode="bilinear", align_corners=False, antialias=True)
        h, w = images.shape[-2:]
        top, left = (h - self.crop) // 2, (w - self.crop) // 2
        images = images[..., top : top + self.crop, left : left + self.crop]
        return (images - self.mean) / self.std

    def identity(self) -> dict[str, Any]:
        return {"resize": self.resize, "crop": self.crop, "interpolation": "bilinear-antialias",
                "mean": IMAGENET_MEAN, "std": IMAGENET_STD}


class PretrainedEncoder(nn.Module):
    """Preprocessing + backbone: frames in [0, 1] -> (N, out_dim)."""

    def __init__(self, name: str, weights: str | None, load: bool = True, resize: int = 256, crop: int = 224):
        super().__init__()
        if name not in ENCODERS:
            raise ValueError(f"Unknown encoder '{name}'. Valid: {', '.join(ENCODERS)}.")
        self.name = name
        self.preprocess = ImagenetPreprocess(resize, crop)
        self.backbone = build_backbone(name, weights, load)
        self.out_dim = self._out_dim(crop)

    def _out_dim(self, crop: int) -> int:
        if self.name == "mvp":
            return 384
        if self.name != "pvr_fused":
            return 2048
        # The compressed maps are flattened unpooled: 11 x (crop/16)^2 + 42 x (crop/32)^2 (+ conv5's 2048);
        # each stride-2 stage (conv1, maxpool, layer2, 3, 4) maps a side n to ceil(n / 2).
        sides = [crop]
        for _ in range(5):
            sides.append((sides[-1] + 1) // 2)
        return 11 * sides[4] ** 2 + 42 * sides[5] ** 2 + 2048

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.backbone(self.preprocess(images))
