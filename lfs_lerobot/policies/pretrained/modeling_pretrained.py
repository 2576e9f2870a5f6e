"""BC policies on pre-trained encoders (PVR, MVP, R3M, or any `encoder=`: lfs_lerobot/encoders/registry.py),
frozen or finetuned, on the frame-stack policy they share with LfS (Flare fusion, MLP head, eval frame
history), with a BatchNorm1d at the head input.

Self-contained checkpoints: the encoder is a submodule, so its weights are saved in model.safetensors and
`from_pretrained` rebuilds the architecture without reading `encoder_weights` (then loads strictly); the
checkpoint's encoder.json keeps the encoder's record (identity, preprocessing, an hf model's config),
read back on loading.
"""

from __future__ import annotations

import json
import logging
import os
import sys
from contextvars import ContextVar
from pathlib import Path
from typing import Any

import torch

from lfs_lerobot.encoders.registry import PretrainedEncoder
from lfs_lerobot.encoders.spec import RECORD_FILE, read_record
from lfs_lerobot.policies.frame_stack.modeling_frame_stack import FrameStackPolicy
from lfs_lerobot.policies.pretrained.configuration_pretrained import (
    FrozenConfig,
    FrozenFtAugConfig,
    FrozenFtConfig,
    MvpConfig,
    MvpFtAugConfig,
    MvpFtConfig,
    PretrainedEncoderConfig,
    PvrConfig,
    PvrFtAugConfig,
    PvrFtConfig,
    R3mConfig,
    R3mFtAugConfig,
    R3mFtConfig,
)
from lfs_lerobot.policies.pretrained.feature_cache import FeatureCache, load_or_build

ENCODE_CHUNK = 64  # frames per frozen forward: bounds activation memory at batch 256 x 3 frames
# The checkpoint `from_pretrained` is loading (its folder or Hub id), None when building a new policy.
_FROM_CHECKPOINT: ContextVar[str | None] = ContextVar("lfs_from_checkpoint", default=None)


def _shout(message: str) -> None:
    logging.warning(message)
    print(f"\n*** WARNING: {message} ***\n", file=sys.stderr, flush=True)


class PretrainedEncoderPolicy(FrameStackPolicy):
    config_class = PretrainedEncoderConfig  # LeRobot requires both on every subclass; this base is not a type
    name = "pretrained_encoder"

    def __init__(self, config: PretrainedEncoderConfig, dataset_stats=None, dataset_meta=None, **kwargs):
        super().__init__(config)
        config.need_encoder()
        checkpoint = _FROM_CHECKPOINT.get()
        if config.random_weights:
            _shout(f"random_weights=true: the {config.encoder_name} encoder is randomly initialised, not "
                   "pre-trained (recorded as random_weights=true in config.json).")
        self.encoder = PretrainedEncoder(config.encoder_name, config.encoder_weights,
                                         load=not (config.random_weights or checkpoint),
                                         resize=config.resize_size, crop=config.crop_size,
                                         feature=config.encoder_feature,
                                         saved=_saved_record(checkpoint) if checkpoint else None,
                                         from_checkpoint=checkpoint is not None)
        if checkpoint and self.encoder.record.get("random_weights") is None:
            self.encoder.record["random_weights"] = config.random_weights
        if not config.finetune:
            # Every encoder tensor, MVP's final LayerNorm included (MVP's own PPO trained that norm).
            self.encoder.requires_grad_(False)
            self.encoder.eval()
        self.build_head(self.encoder.out_dim, input_norm=True)
        self._dataset_meta = dataset_meta  # what the feature cache embeds (set by LeRobot's make_policy)
        self._cache: FeatureCache | None = None

    @classmethod
    def from_pretrained(cls, pretrained_name_or_path, *, strict: bool = True, **kwargs):
        """Strict by default: a checkpoint missing encoder keys must fail, not leave a random encoder."""
        token = _FROM_CHECKPOINT.set(str(pretrained_name_or_path))
        try:
            return super().from_pretrained(pretrained_name_or_path, strict=strict, **kwargs)
        finally:
            _FROM_CHECKPOINT.reset(token)

    def _save_pretrained(self, save_directory: Path, *args, **kwargs) -> None:
        super()._save_pretrained(save_directory, *args, **kwargs)
        (Path(save_directory) / RECORD_FILE).write_text(json.dumps(self.encoder.record, indent=2))

    def train(self, mode: bool = True):
        super().train(mode)
        if not self.config.finetune:
            self.encoder.eval()  # a frozen encoder's BatchNorm statistics never move
        return self

    def encode(self, stack: torch.Tensor) -> torch.Tensor:
        if self.config.finetune:
            return super().encode(stack)
        b, t = stack.shape[:2]
        with torch.no_grad():
            out = torch.cat([self.encoder(chunk) for chunk in stack.flatten(0, 1).split(ENCODE_CHUNK)])
        return out.view(b, t, -1)

    def features(self, batch: dict) -> torch.Tensor:
        # LeRobot's training batches carry each sample's dataset frame index: read the stack from the cache.
        if self.config.uses_feature_cache and "index" in batch:
            cache = self.feature_cache().to(batch["index"].device)
            self._cache = cache
            return cache.lookup(batch["index"], batch["episode_index"], self.config.stack_offsets)
        return super().features(batch)

    def feature_cache(self) -> FeatureCache:
        """Loaded (or built) on first use, once the encoder holds its final weights."""
        if self._cache is None:
            meta = self._dataset_meta
            if meta is None or not hasattr(meta, "root"):
                raise RuntimeError("feature_cache=true needs the dataset's metadata (LeRobot's make_policy "
                                   "with ds_meta) to embed its frames; or set feature_cache=false.")
            cfg = self.config
            identity = self.encoder.cache_identity()
            cache_dir = Path(cfg.feature_cache_dir).expanduser() if cfg.feature_cache_dir else None
            self._cache = load_or_build(meta, self.camera_key, self.encoder, identity, cache_dir,
                                        cfg.feature_cache_batch_size, side=self.side)
        return self._cache


def _saved_record(checkpoint: str) -> dict[str, Any] | None:
    """The encoder record of the checkpoint being loaded: a local folder's encoder.json, or the Hub
    repo's; None for checkpoints made before records were written."""
    if os.path.isdir(checkpoint):
        return read_record(checkpoint)
    try:
        from huggingface_hub import hf_hub_download

        return read_record(Path(hf_hub_download(checkpoint, RECORD_FILE)).parent)
    except Exception:  # no record there (an older checkpoint), or the Hub is out of reach
        return None


class FrozenPolicy(PretrainedEncoderPolicy):
    config_class = FrozenConfig
    name = "frozen"


class FrozenFtPolicy(PretrainedEncoderPolicy):
    config_class = FrozenFtConfig
    name = "frozen_ft"


class FrozenFtAugPolicy(PretrainedEncoderPolicy):
    config_class = FrozenFtAugConfig
    name = "frozen_ft_aug"


class PvrPolicy(PretrainedEncoderPolicy):
    config_class = PvrConfig
    name = "pvr"


class PvrFtPolicy(PretrainedEncoderPolicy):
    config_class = PvrFtConfig
    name = "pvr_ft"


class PvrFtAugPolicy(PretrainedEncoderPolicy):
    config_class = PvrFtAugConfig
    name = "pvr_ft_aug"


class MvpPolicy(PretrainedEncoderPolicy):
    config_class = MvpConfig
    name = "mvp"


class MvpFtPolicy(PretrainedEncoderPolicy):
    config_class = MvpFtConfig
    name = "mvp_ft"


class MvpFtAugPolicy(PretrainedEncoderPolicy):
    config_class = MvpFtAugConfig
    name = "mvp_ft_aug"


class R3mPolicy(PretrainedEncoderPolicy):
    config_class = R3mConfig
    name = "r3m"


class R3mFtPolicy(PretrainedEncoderPolicy):
    config_class = R3mFtConfig
    name = "r3m_ft"


class R3mFtAugPolicy(PretrainedEncoderPolicy):
    config_class = R3mFtAugConfig
    name = "r3m_ft_aug"
