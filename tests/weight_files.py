"""Random-weight checkpoints in exactly the published formats of R3M, PVR (MoCo) and MVP (MAE): the same
nesting, prefixes and extra keys the loaders must drop (facts: shared/reference/pretrained-encoders.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
from torch import nn

from lfs_lerobot.encoders.resnet import pvr_compressed, resnet50_trunk
from lfs_lerobot.encoders.vit import mvp_vit_s16

FILENAMES = {"r3m": "r3m_50.pt", "pvr": "moco_aug.pth.tar", "pvr_l3": "moco_aug_l3.pth",
             "pvr_l4": "moco_aug_l4.pth", "mvp": "mae_pretrain_hoi_vit_small.pth"}


def randomized(build, seed: int) -> nn.Module:
    """Default (random) init under `seed`, with non-trivial BatchNorm statistics."""
    torch.manual_seed(seed)
    module = build()
    for bn in (m for m in module.modules() if isinstance(m, nn.BatchNorm2d)):
        bn.running_mean.uniform_(-0.1, 0.1)
        bn.running_var.uniform_(0.5, 1.5)
    return module


def net(kind: str, seed: int) -> nn.Module:
    build = {"r3m": resnet50_trunk, "pvr": resnet50_trunk, "pvr_l3": lambda: pvr_compressed(3),
             "pvr_l4": lambda: pvr_compressed(4), "mvp": mvp_vit_s16}[kind]
    return randomized(build, seed).eval()


def write_r3m(path: Path, model: nn.Module) -> None:
    """`torch.save({'r3m': DataParallel(R3M).state_dict()})`: module.convnet.* + language heads."""
    state = {f"module.convnet.{k}": v for k, v in model.state_dict().items()}
    state["module.lang_enc.model.embeddings.word_embeddings.weight"] = torch.randn(8, 4)
    state["module.lang_rew.pred.0.weight"] = torch.randn(4, 4)
    state["module.lang_rew.pred.0.bias"] = torch.randn(4)
    torch.save({"r3m": state, "global_step": 100}, path)


def write_moco(path: Path, model: nn.Module, layer: int = 5) -> None:
    """MoCo's `checkpoint_*.pth.tar`: encoder_q (+ its v2 MLP fc), encoder_k, queue; l3 / l4 files also
    hold a module at index 2 of the compressed layer (and l3 stray layer4 keys) that PVR drops."""
    q = dict(model.state_dict())
    q |= {"fc.0.weight": torch.randn(16, 8), "fc.0.bias": torch.randn(16), "fc.2.weight": torch.randn(4, 16),
          "fc.2.bias": torch.randn(4)}
    if layer == 3:
        q |= {"layer3.2.weight": torch.randn(4, 11), "layer4.0.conv1.weight": torch.randn(2, 2)}
    elif layer == 4:
        q |= {"layer4.2.weight": torch.randn(4, 42)}
    state = {f"module.encoder_q.{k}": v for k, v in q.items()}
    state |= {f"module.encoder_k.{k}": v for k, v in q.items()}  # shared storage keeps the file small
    state |= {"module.queue": torch.randn(128, 256), "module.queue_ptr": torch.zeros(1, dtype=torch.long)}
    optimizer = {"state": {}, "param_groups": [{"lr": 0.03, "momentum": 0.9, "params": [0, 1]}]}
    torch.save({"epoch": 200, "arch": "resnet50", "state_dict": state, "optimizer": optimizer}, path)


def write_mae(path: Path, model: nn.Module) -> None:
    """MAE's release format `{'model': encoder state_dict}` with timm names; MAE training files may also
    carry `epoch` and `args` (an argparse.Namespace) and decoder keys."""
    state = dict(model.state_dict())
    state |= {"mask_token": torch.zeros(1, 1, 384), "decoder_embed.weight": torch.randn(8, 384)}
    args = argparse.Namespace(model="mae_vit_small_patch16", mask_ratio=0.75, lr=None, input_size=224)
    torch.save({"model": state, "epoch": 399, "args": args}, path)


def write_all(folder: Path, seed: int = 0) -> dict[str, Path]:
    """Every published file, under its published name, in one folder (PVR fused reads the folder)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = {kind: folder / name for kind, name in FILENAMES.items()}
    write_r3m(paths["r3m"], net("r3m", seed))
    write_moco(paths["pvr"], net("pvr", seed + 1))
    write_moco(paths["pvr_l3"], net("pvr_l3", seed + 2), layer=3)
    write_moco(paths["pvr_l4"], net("pvr_l4", seed + 3), layer=4)
    write_mae(paths["mvp"], net("mvp", seed + 4))
    return paths
