"""Training-time image augmentations, applied on the batch (one random draw per sample, shared by
every frame of that sample's stack) inside the policy's forward pass."""

from __future__ import annotations

import torch
import torch.nn.functional as F


def random_shift(stack: torch.Tensor, pad: int, generator: torch.Generator | None = None) -> torch.Tensor:
    """Exact integer translation by up to `pad` pixels in x and y, with replicate padding.

    stack: (B, T, C, H, W). All T frames of a sample get the same shift. Vectorised: one gather
    over the batch, no per-sample Python loop.
    """
    if pad <= 0:
        return stack
    b, t, c, h, w = stack.shape
    padded = F.pad(stack.reshape(b, t * c, h, w), (pad, pad, pad, pad), mode="replicate")
    shifts = torch.randint(0, 2 * pad + 1, (b, 2), device=stack.device, generator=generator)
    rows = (torch.arange(h, device=stack.device)[None, :] + shifts[:, :1]).view(b, 1, h, 1)
    cols = (torch.arange(w, device=stack.device)[None, :] + shifts[:, 1:]).view(b, 1, 1, w)
    rows = rows.expand(b, t * c, h, w + 2 * pad)
    out = padded.gather(2, rows)
    out = out.gather(3, cols.expand(b, t * c, h, w))
    return out.view(b, t, c, h, w)


def center_crop(images: torch.Tensor, size: int) -> torch.Tensor:
    """Center crop of the last two dims to size x size."""
    h, w = images.shape[-2:]
    top, left = (h - size) // 2, (w - size) // 2
    return images[..., top : top + size, left : left + size]
