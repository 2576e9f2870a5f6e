"""The built-in pre-trained encoders (R3M, PVR, MVP): where their published weights are, their licenses,
and their preprocessing (resize 256 -> center crop 224 -> ImageNet mean/std): the registry's `builtin`
source (registry.py)."""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import nn

from lfs_lerobot.encoders.preprocess import IMAGENET_MEAN, IMAGENET_STD
from lfs_lerobot.encoders.resnet import (
    MOCO_FORMAT,
    R3M_FORMAT,
    FusedEncoder,
    moco_state_dict,
    pvr_compressed,
    r3m_state_dict,
    resnet50_trunk,
)
from lfs_lerobot.encoders.spec import Built, EncoderRef, Preprocessing
from lfs_lerobot.encoders.vit import MAE_FORMAT, mae_state_dict, mvp_vit_s16
from lfs_lerobot.encoders.weights import download, load_weights
from lfs_lerobot.paths import encoder_weights_dir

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


def builtin_encoder(ref: EncoderRef, weights: str | None, load: bool, feature: str | None,
                    saved: dict[str, Any] | None) -> Built:
    """The registry's builder for `pvr`, `pvr_fused`, `mvp`, `r3m`: their published-format files."""
    spec = ENCODERS[ref.name]
    info: dict[str, Any] = {"license": spec.license}
    if load:
        info["weights_files"] = [str(f) for f in weight_files(ref.name, weights)]
    prep = Preprocessing(224, 256, IMAGENET_MEAN, IMAGENET_STD, "bilinear")
    return Built(build_backbone(ref.name, weights, load), prep, None, info)
