"""Configs of the LfS behavior-cloning policies: `lfs`, `lfs_aug`, `lfs_jitter`, `lfs_overlay`.

They differ only in the training augmentation. Image pipeline, in this order:
training: random shift (replicate-pad by `shift_pad_fraction` of the side, random crop back to
the side; 12 px at 256) -> center crop to `crop_fraction` of the side (224 at 256) -> encoder;
evaluation: center crop -> encoder.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs import NormalizationMode, PreTrainedConfig
from lerobot.optim import AdamConfig

AUGMENTATIONS = ("none", "shift")


@PreTrainedConfig.register_subclass("lfs")
@dataclass
class LfsConfig(PreTrainedConfig):
    n_obs_steps: int = 3  # frame stack, fused Flare-style in feature space
    image_key: str | None = None  # which camera to use; None = the only/first one
    augmentation: str = "none"
    crop_fraction: float = 0.875
    shift_pad_fraction: float = 12 / 256
    num_conv_layers: int = 5
    num_filters: int = 32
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
        if self.augmentation not in AUGMENTATIONS:
            raise ValueError(f"Unknown augmentation '{self.augmentation}'. Valid: {', '.join(AUGMENTATIONS)}.")

    @property
    def observation_delta_indices(self) -> list[int]:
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
            raise ValueError("LfS policies need at least one image feature (observation.images.<camera>).")
        if self.image_key is None:
            return keys[0]
        key = self.image_key if self.image_key.startswith("observation.") else f"observation.images.{self.image_key}"
        if key not in keys:
            raise ValueError(f"image_key '{self.image_key}' is not an input image; available: {', '.join(keys)}.")
        return key

    def validate_features(self) -> None:
        _ = self.camera_key
        if self.use_state and self.robot_state_feature is None:
            raise ValueError("use_state=true needs an observation.state feature in the dataset.")


@PreTrainedConfig.register_subclass("lfs_aug")
@dataclass
class LfsAugConfig(LfsConfig):
    augmentation: str = "shift"
