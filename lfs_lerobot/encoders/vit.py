"""MVP's ViT-S/16 (Xiao et al. 2022): timm's VisionTransformer with MVP's arguments, CLS token after the
final LayerNorm (384-d), and the key filter for MVP's released MAE-format files."""

from __future__ import annotations

from functools import partial
from typing import Any

import torch
from torch import nn

MAE_FORMAT = "MAE/timm checkpoint {'model': state_dict} with plain timm ViT-S/16 keys (cls_token, blocks.*)"


def mvp_vit_s16() -> nn.Module:
    """(N, 3, H, W) -> (N, 384). 12 heads as MVP (timm's vit_small has 6: the same shapes, so 6-head weights
    would load silently and compute other features). dynamic_img_size: the 224-px position table is used
    as is at 224 and interpolated at other sizes (tests run at small sizes)."""
    # imported here: timm costs seconds at import, and only MVP (and timm: encoders) need it
    from timm.models.vision_transformer import VisionTransformer

    return VisionTransformer(img_size=224, patch_size=16, embed_dim=384, depth=12, num_heads=12, mlp_ratio=4,
                             qkv_bias=True, norm_layer=partial(nn.LayerNorm, eps=1e-6), num_classes=0,
                             global_pool="token", dynamic_img_size=True)


def mae_state_dict(checkpoint: dict[str, Any]) -> dict[str, torch.Tensor]:
    """MVP's `mae_pretrain_*_vit_small.pth`: the encoder under 'model'; MAE decoder keys, if any, dropped."""
    state = {k.removeprefix("module."): v for k, v in checkpoint["model"].items()}
    return {k: v for k, v in state.items() if not k.startswith(("decoder", "mask_token", "head."))}
