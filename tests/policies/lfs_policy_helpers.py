"""Tiny LfS policies built through LeRobot's real factory (CPU, 64 px frames); imported by the tests
(a plain module, not a conftest, so its name cannot clash with other test folders)."""

from __future__ import annotations

from types import SimpleNamespace

import torch
from lerobot.policies.factory import make_policy, make_policy_config
from lerobot.utils.constants import ACTION

import lerobot_policy_lfs  # noqa: F401  (import = registration, as LeRobot does)
from lfs_lerobot.policies.lfs.modeling_lfs import LfsPolicy

POLICY_TYPES = ("lfs", "lfs_aug", "lfs_jitter", "lfs_overlay")
CAMERA = "observation.images.top"
SIZE, ACTION_DIM = 64, 4


def build_policy(policy_type: str, size: int = SIZE, **overrides) -> LfsPolicy:
    """make_policy from a stand-in dataset metadata (only `features` and `stats` are read)."""
    features = {
        CAMERA: {"dtype": "video", "shape": (size, size, 3), "names": ["height", "width", "channels"]},
        ACTION: {"dtype": "float32", "shape": (ACTION_DIM,), "names": None},
    }
    cfg = make_policy_config(policy_type, device="cpu", push_to_hub=False, **overrides)
    policy = make_policy(cfg, ds_meta=SimpleNamespace(features=features, stats=None))
    assert isinstance(policy, LfsPolicy)
    return policy


def random_batch(b: int = 4, t: int = 3, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return {
        CAMERA: torch.rand(b, t, 3, SIZE, SIZE, generator=g),
        ACTION: torch.rand(b, ACTION_DIM, generator=g) * 2 - 1,
    }

