"""Encoders for the registry's tests, made here with random weights (nothing is downloaded): a timm test
model's weight files, a tiny transformers ViT saved to a folder, a module of researcher factories."""

from __future__ import annotations

import textwrap
from pathlib import Path

import timm
import torch
from safetensors.torch import save_file


def timm_weights(path: Path, seed: int):
    """A state dict of the full model (its classifier too, which the loader drops), and the model."""
    torch.manual_seed(seed)
    model = timm.create_model("test_resnet")
    state = model.state_dict()
    if path.suffix == ".safetensors":
        save_file(state, path)
    else:  # a training script's checkpoint: nested, DataParallel prefixes
        torch.save({"epoch": 3, "state_dict": {f"module.{k}": v for k, v in state.items()}}, path)
    model.reset_classifier(0)
    return model


def save_tiny_vit(folder: Path, seed: int = 0, processor: bool = True):
    """A 2-layer ViT at 32 px built from a config, saved as transformers saves a model (no download)."""
    from transformers import ViTConfig, ViTImageProcessor, ViTModel

    torch.manual_seed(seed)
    model = ViTModel(ViTConfig(image_size=32, patch_size=8, hidden_size=32, num_hidden_layers=2,
                               num_attention_heads=2, intermediate_size=64))
    model.save_pretrained(folder)
    if processor:
        ViTImageProcessor(size={"height": 32, "width": 32}, image_mean=[0.4, 0.5, 0.6],
                          image_std=[0.2, 0.3, 0.4], resample=3).save_pretrained(folder)
    (folder / "README.md").write_text("---\nlicense: apache-2.0\n---\n# tiny\n")
    return model.eval()


FACTORIES = '''
import torch
from torch import nn


class Pool(nn.Module):
    """(N, 3, H, W) -> (N, 3): the channel means, through a layer with weights."""

    def __init__(self, dim=3):
        super().__init__()
        self.proj = nn.Linear(3, dim)

    def forward(self, x):
        return self.proj(x.mean((2, 3)))


def make():  # the dict form
    return {"module": Pool(8), "input_size": 24, "mean": [0.5, 0.5, 0.5], "std": [0.25, 0.25, 0.25],
            "feature_dim": 8, "license": "MIT"}


def make_module():  # the attribute form
    module = Pool(4)
    module.input_size, module.resize_size, module.mean, module.std = 16, 20, (0, 0, 0), (1, 1, 1)
    module.feature_dim = 4
    return module


def wrong_shape():
    return {"module": nn.Conv2d(3, 2, 3), "input_size": 16, "mean": [0, 0, 0], "std": [1, 1, 1],
            "feature_dim": 2}


def wrong_dim():
    return {"module": Pool(5), "input_size": 16, "mean": [0, 0, 0], "std": [1, 1, 1], "feature_dim": 6}


def incomplete():
    return {"module": Pool(5), "input_size": 16}


def not_a_module():
    return "a string"
'''



def write_factories(folder: Path) -> Path:
    """`lab_encoders.py` in `folder` (import it as lab_encoders with the folder on the path)."""
    path = folder / "lab_encoders.py"
    path.write_text(textwrap.dedent(FACTORIES))
    return path
