"""Configs of the pre-trained-representation BC policies (the paper's PVR / MVP / R3M rows and Table 4):

- `pvr`, `mvp`, `r3m`: frozen encoder (eval mode, no gradients), features cached per dataset;
- `<name>_ft`: the encoder finetuned with BC, no augmentation;
- `<name>_ft_aug`: finetuned with random shift (12 px at 256).

Image pipeline: [training, `_ft_aug`: random shift] -> resize 256 -> center crop 224 -> ImageNet mean/std
-> encoder, per frame -> Flare fusion -> BatchNorm1d -> the frame-stack MLP head. Images only, as LfS.
"""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from lfs_lerobot.policies.frame_stack.configuration_frame_stack import FrameStackConfig

ENCODER_NAMES = ("pvr", "mvp", "r3m")


@dataclass
class PretrainedEncoderConfig(FrameStackConfig):
    """Shared by the nine types below; not a type itself."""

    # The pre-trained representation: "pvr", "mvp" or "r3m" (set by each type).
    encoder: str = "r3m"
    # Train the encoder with BC (the `_ft` types) instead of keeping it frozen.
    finetune: bool = False
    # A local checkpoint in the published format (PVR fused: a folder of its three files); None downloads
    # it. A policy loaded from its own checkpoint never reads this: model.safetensors holds the encoder.
    encoder_weights: str | None = None
    # Explicit opt-in to an untrained encoder; recorded in config.json.
    random_weights: bool = False
    # PVR: concatenate the layer-3 and layer-4 compressed features with conv5 (6262-d, three files).
    pvr_fused: bool = False
    # Resize the short side to this many pixels, before the center crop.
    resize_size: int = 256
    # Center crop side fed to the encoder (after the resize; ImageNet mean/std follow).
    crop_size: int = 224
    # Frozen encoders: embed every dataset frame once, train the head on the stored features.
    feature_cache: bool = True
    # Where feature caches live; None: $HF_LEROBOT_HOME/lfs/feature_cache.
    feature_cache_dir: str | None = None
    # Frames per encoder forward while building the cache.
    feature_cache_batch_size: int = 64

    def __post_init__(self):
        super().__post_init__()
        if self.encoder not in ENCODER_NAMES:
            raise ValueError(f"Unknown encoder '{self.encoder}'. Valid: {', '.join(ENCODER_NAMES)}.")
        if self.pvr_fused and self.encoder != "pvr":
            raise ValueError("pvr_fused=true is a PVR option.")
        if self.augmentation != "none" and not self.finetune:
            raise ValueError("A frozen encoder trains on fixed (cached) features: augmentation needs "
                             "finetune=true.")
        if self.crop_size > self.resize_size:
            raise ValueError(f"crop_size {self.crop_size} exceeds resize_size {self.resize_size}.")

    @property
    def encoder_name(self) -> str:
        return "pvr_fused" if self.pvr_fused else self.encoder

    @property
    def uses_feature_cache(self) -> bool:
        return self.feature_cache and not self.finetune

    @property
    def observation_delta_indices(self) -> list[int] | None:
        # With the cache the stack comes from stored features (by the batch's frame index): the loader
        # then decodes only the current frame, not the whole stack.
        return None if self.uses_feature_cache else super().observation_delta_indices

    @property
    def stack_offsets(self) -> list[int]:
        return list(range(1 - self.n_obs_steps, 1))


@PreTrainedConfig.register_subclass("pvr")
@dataclass
class PvrConfig(PretrainedEncoderConfig):
    encoder: str = "pvr"


@PreTrainedConfig.register_subclass("pvr_ft")
@dataclass
class PvrFtConfig(PvrConfig):
    finetune: bool = True


@PreTrainedConfig.register_subclass("pvr_ft_aug")
@dataclass
class PvrFtAugConfig(PvrFtConfig):
    augmentation: str = "shift"


@PreTrainedConfig.register_subclass("mvp")
@dataclass
class MvpConfig(PretrainedEncoderConfig):
    encoder: str = "mvp"


@PreTrainedConfig.register_subclass("mvp_ft")
@dataclass
class MvpFtConfig(MvpConfig):
    finetune: bool = True


@PreTrainedConfig.register_subclass("mvp_ft_aug")
@dataclass
class MvpFtAugConfig(MvpFtConfig):
    augmentation: str = "shift"


@PreTrainedConfig.register_subclass("r3m")
@dataclass
class R3mConfig(PretrainedEncoderConfig):
    encoder: str = "r3m"


@PreTrainedConfig.register_subclass("r3m_ft")
@dataclass
class R3mFtConfig(R3mConfig):
    finetune: bool = True


@PreTrainedConfig.register_subclass("r3m_ft_aug")
@dataclass
class R3mFtAugConfig(R3mFtConfig):
    augmentation: str = "shift"
