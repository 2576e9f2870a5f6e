"""Configs of the pre-trained-representation BC policies (the paper's PVR / MVP / R3M rows and Table 4,
and any other encoder):

- `pvr`, `mvp`, `r3m`, and `frozen` with `encoder=` (timm:<model>, hf:<repo or folder>,
  <module>:<factory>, or a built-in name; lfs_lerobot/encoders/spec.py): frozen encoder (eval mode, no
  gradients), features cached per dataset;
- `<name>_ft`: the encoder finetuned with BC, no augmentation;
- `<name>_ft_aug`: finetuned with random shift (12 px at 256).

Image pipeline: [training, `_ft_aug`: random shift] -> resize -> center crop -> mean/std (the encoder's
own: 256 / 224 / ImageNet for PVR, MVP, R3M) -> encoder, per frame -> Flare fusion -> BatchNorm1d -> the
frame-stack MLP head. Images only, as LfS.
"""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from lfs_lerobot.encoders.spec import FEATURES, parse_encoder
from lfs_lerobot.policies.frame_stack.configuration_frame_stack import FrameStackConfig

ENCODER_NAMES = ("pvr", "mvp", "r3m")
# The policy types (and their _ft / _ft_aug variants) built on a pre-trained encoder; `frozen` takes any.
PRETRAINED_TYPES = (*ENCODER_NAMES, "frozen")


@dataclass
class PretrainedEncoderConfig(FrameStackConfig):
    """Shared by the twelve types below; not a type itself."""

    # The pre-trained representation (lfs_lerobot/encoders/spec.py): "pvr", "mvp", "r3m" (set by those
    # types), or for the `frozen` types timm:<model>, hf:<repo id or folder>, <module>:<factory>.
    encoder: str = "r3m"
    # Train the encoder with BC (the `_ft` types) instead of keeping it frozen.
    finetune: bool = False
    # A local checkpoint in the published format (PVR fused: a folder of its three files; timm, hf and
    # factories: a state dict); None downloads it (timm, hf: their own cached download). A policy loaded
    # from its own checkpoint never reads this: model.safetensors holds the encoder.
    encoder_weights: str | None = None
    # hf: encoders: the feature, pooler_output, cls (first token) or mean (of all tokens); None: the
    # model's pooler_output where it has one, else cls.
    encoder_feature: str | None = None
    # Explicit opt-in to an untrained encoder; recorded in config.json.
    random_weights: bool = False
    # PVR: concatenate the layer-3 and layer-4 compressed features with conv5 (6262-d, three files).
    pvr_fused: bool = False
    # Resize the short side to this many pixels, before the center crop; None: the encoder's own (256
    # for PVR, MVP, R3M; timm: input size / crop_pct; hf: its preprocessor_config.json).
    resize_size: int | None = None
    # Center crop side fed to the encoder (after the resize; its mean/std follow); None: the encoder's
    # own input size (224 for PVR, MVP, R3M).
    crop_size: int | None = None
    # Frozen encoders: embed every dataset frame once, train the head on the stored features.
    feature_cache: bool = True
    # Where feature caches live; None: $HF_LEROBOT_HOME/lfs/feature_cache.
    feature_cache_dir: str | None = None
    # Frames per encoder forward while building the cache.
    feature_cache_batch_size: int = 64

    def __post_init__(self):
        super().__post_init__()
        # An empty encoder (a `frozen` type's default) is refused when the policy is built (need_encoder).
        ref = parse_encoder(self.encoder) if self.encoder else None
        if self.pvr_fused and self.encoder != "pvr":
            raise ValueError("pvr_fused=true is a PVR option.")
        hf = ref is not None and ref.source == "hf"
        if self.encoder_feature is not None and (not hf or self.encoder_feature not in FEATURES):
            raise ValueError(f"encoder_feature={self.encoder_feature}: an hf: encoder's "
                             f"{', '.join(FEATURES)}.")
        if self.random_weights and ref is not None and ref.source == "module":
            raise ValueError(f"random_weights=true: the weights of {self.encoder} are what its factory "
                             "builds.")
        if self.augmentation != "none" and not self.finetune:
            raise ValueError("A frozen encoder trains on fixed (cached) features: augmentation needs "
                             "finetune=true.")
        if self.crop_size and self.resize_size and self.crop_size > self.resize_size:
            raise ValueError(f"crop_size {self.crop_size} exceeds resize_size {self.resize_size}.")

    def need_encoder(self) -> None:
        if not self.encoder:
            raise ValueError(f"The {self.type} policy needs an encoder: --policy.encoder=timm:<model>, "
                             "hf:<repo id or folder>, <module>:<factory>, pvr, mvp or r3m.")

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
    resize_size: int | None = 256  # the built-in encoders' own sizes (explain=true shows them)
    crop_size: int | None = 224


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
    resize_size: int | None = 256  # the built-in encoders' own sizes (explain=true shows them)
    crop_size: int | None = 224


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
    resize_size: int | None = 256  # the built-in encoders' own sizes (explain=true shows them)
    crop_size: int | None = 224


@PreTrainedConfig.register_subclass("r3m_ft")
@dataclass
class R3mFtConfig(R3mConfig):
    finetune: bool = True


@PreTrainedConfig.register_subclass("r3m_ft_aug")
@dataclass
class R3mFtAugConfig(R3mFtConfig):
    augmentation: str = "shift"


@PreTrainedConfig.register_subclass("frozen")
@dataclass
class FrozenConfig(PretrainedEncoderConfig):
    """Any encoder, frozen: `--policy.encoder=timm:resnet18` (required)."""

    encoder: str = ""


@PreTrainedConfig.register_subclass("frozen_ft")
@dataclass
class FrozenFtConfig(FrozenConfig):
    finetune: bool = True


@PreTrainedConfig.register_subclass("frozen_ft_aug")
@dataclass
class FrozenFtAugConfig(FrozenFtConfig):
    augmentation: str = "shift"
