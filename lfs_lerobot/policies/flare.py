"""Flare-style fusion of a frame stack in feature space."""

from __future__ import annotations

import torch


def flare_fuse(features: torch.Tensor) -> torch.Tensor:
    """(B, T, D), oldest first -> (B, T*D): concat(e[1]-e[0], ..., e[T-1]-e[T-2], e[T-1]).

    For T=3: concat(e[t-1] - e[t-2], e[t] - e[t-1], e[t]). Repeating the first frame at an episode
    start makes the differences zero.
    """
    diffs = features[:, 1:] - features[:, :-1]
    return torch.cat([diffs.flatten(1), features[:, -1]], dim=1)
