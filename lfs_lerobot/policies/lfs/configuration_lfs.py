"""Configs of the LfS behavior-cloning policies: `lfs`, `lfs_aug`, `lfs_jitter`, `lfs_overlay`.

They differ only in the default `augmentation`. Image pipeline, in this order:
training: random shift (replicate-pad by `shift_pad_fraction` of the side, random crop back to
the side; 12 px at 256; every augmentation but "none") -> center crop to `crop_fraction` of the
side (224 at 256) -> "jitter": color jitter, or "overlay": random overlay -> encoder;
evaluation: center crop -> encoder.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from lerobot.configs import NormalizationMode, PreTrainedConfig
from lerobot.optim import AdamConfig

# "jitter" and "overlay" come on top of the random shift.
AUGMENTATIONS = ("none", "shift", "jitter", "overlay")


@dataclass
class FrameStackConfig(PreTrainedConfig):
    """Fields and LeRobot hooks shared by every frame-stack BC policy here (LfS and the pre-trained
    encoders): per-frame encoder -> Flare fusion -> MLP head. Not a policy type itself."""

    valid_augmentations: ClassVar[tuple[str, ...]] = AUGMENTATIONS
    n_obs_steps: int = 3  # frame stack, fused Flare-style in feature space
    image_key: str | None = None  # which camera to use; None = the only/first one
    augmentation: str = "none"
    shift_pad_fraction: float = 12 / 256
    hidden_dim: int = 256
    num_hidden_layers: int = 3
    use_state: bool = False  # concatenate observation.state after fusion (off in the paper)
    lr: float = 1e-3
    # The paper regresses raw actions (already in [-1, 1]) and feeds pixels in [0, 1].
    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            "VISUAL": NormalizationMode.IDENTITY,
            "STATE": NormalizationMode.MEAN_STD,
            "ACTION": NormalizationMode.IDENTITY,
        }
    )

    def __post_init__(self):
        super().__post_init__()
        if self.augmentation not in self.valid_augmentations:
            valid = ", ".join(self.valid_augmentations)
            raise ValueError(f"Unknown augmentation '{self.augmentation}'. Valid: {valid}.")

    @property
    def observation_delta_indices(self) -> list[int] | None:
        return list(range(1 - self.n_obs_steps, 1))

    @property
    def action_delta_indices(self) -> None:
        return None

    @property
    def reward_delta_indices(self) -> None:
        return None

    def get_optimizer_preset(self) -> AdamConfig:
        # Adam, no weight decay; the paper clips no gradients (a huge norm keeps LeRobot's clip inert).
        return AdamConfig(lr=self.lr, weight_decay=0.0, grad_clip_norm=1e6)

    def get_scheduler_preset(self) -> None:
        return None

    @property
    def camera_key(self) -> str:
        keys = list(self.image_features)
        if not keys:
            raise ValueError("These policies need at least one image feature (observation.images.<camera>).")
        if self.image_key is None:
            return keys[0]
        key = self.image_key
        if not key.startswith("observation."):
            key = f"observation.images.{key}"
        if key not in keys:
            available = ", ".join(keys)
            raise ValueError(f"image_key '{self.image_key}' is not an input image; available: {available}.")
        return key

    def validate_features(self) -> None:
        _ = self.camera_key
        if self.use_state and self.robot_state_feature is None:
            raise ValueError("use_state=true needs an observation.state feature in the dataset.")


@PreTrainedConfig.register_subclass("lfs")
@dataclass
class LfsConfig(FrameStackConfig):
    crop_fraction: float = 0.875
    # Color jitter strengths (RAD's "strong" setting): factors ~ U[1-s, 1+s], hue ~ U[-h, h] turns.
    jitter_brightness: float = 0.4
    jitter_contrast: float = 0.4
    jitter_saturation: float = 0.4
    jitter_hue: float = 0.5
    # Random overlay (SODA/SVEA): frame * (1 - alpha) + image * alpha.
    overlay_alpha: float = 0.5
    overlay_dir: str | None = None  # folder of images (e.g. Places365); None = scikit-image's samples
    overlay_max_images: int = 1000  # a fixed random subset of a large folder, kept in memory
    num_conv_layers: int = 5
    num_filters: int = 32

    def __post_init__(self):
        super().__post_init__()
        for name in ("jitter_brightness", "jitter_contrast", "jitter_saturation"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}.")
        if not 0 <= self.jitter_hue <= 0.5:
            raise ValueError(f"jitter_hue must be in [0, 0.5] (a fraction of a turn), got {self.jitter_hue}.")
        if not 0 <= self.overlay_alpha <= 1:
            raise ValueError(f"overlay_alpha must be in [0, 1], got {self.overlay_alpha}.")
        if self.overlay_max_images < 1:
            raise ValueError(f"overlay_max_images must be >= 1, got {self.overlay_max_images}.")


@PreTrainedConfig.register_subclass("lfs_aug")
@dataclass
class LfsAugConfig(LfsConfig):
    augmentation: str = "shift"


@PreTrainedConfig.register_subclass("lfs_jitter")
@dataclass
class LfsJitterConfig(LfsConfig):
    augmentation: str = "jitter"


@PreTrainedConfig.register_subclass("lfs_overlay")
@dataclass
class LfsOverlayConfig(LfsConfig):
    augmentation: str = "overlay"
