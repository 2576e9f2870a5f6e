"""Configs of the LfS behavior-cloning policies: `lfs`, `lfs_aug`, `lfs_jitter`, `lfs_overlay`.

They differ only in the default `augmentation`. Each field's one default is here or, for the fields
the pre-trained-encoder policies share, in FrameStackConfig (policies/frame_stack/). The model is
drawn, with its shapes, in modeling_lfs.py.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from lerobot.configs import PreTrainedConfig

from lfs_lerobot.policies.frame_stack.configuration_frame_stack import FrameStackConfig

# "jitter" and "overlay" come on top of the random shift.
AUGMENTATIONS = ("none", "shift", "jitter", "overlay")


@PreTrainedConfig.register_subclass("lfs")
@dataclass
class LfsConfig(FrameStackConfig):
    """`lfs`: the paper's LfS row, no augmentation."""

    valid_augmentations: ClassVar[tuple[str, ...]] = AUGMENTATIONS
    # Center crop to this fraction of the side, in training and evaluation (224 at 256).
    crop_fraction: float = 0.875
    # Color jitter ("jitter", RAD's strong setting): brightness factor ~ U[1 - s, 1 + s].
    jitter_brightness: float = 0.4
    # Color jitter: contrast factor ~ U[1 - s, 1 + s].
    jitter_contrast: float = 0.4
    # Color jitter: saturation factor ~ U[1 - s, 1 + s].
    jitter_saturation: float = 0.4
    # Color jitter: hue shift ~ U[-h, h] of a full turn (h <= 0.5).
    jitter_hue: float = 0.5
    # Random overlay ("overlay", SODA/SVEA): frame * (1 - alpha) + image * alpha.
    overlay_alpha: float = 0.5
    # Random overlay: a folder of images (e.g. Places365); None: scikit-image's bundled samples.
    overlay_dir: str | None = None
    # Random overlay: a fixed random subset of a large folder, kept in memory.
    overlay_max_images: int = 1000
    # ConvNet: [Conv 3x3 stride 2 -> BatchNorm2d -> ReLU] layers.
    num_conv_layers: int = 5
    # ConvNet: channels of every layer.
    num_filters: int = 32
    # Training: run the ConvNet through torch.compile (inductor fuses each BatchNorm and ReLU into one
    # pass, the step's memory-bound half on CPU); the same model, within float rounding. Its one-time
    # compile takes about a minute on CPU, so `lerobot train` turns it on for long runs only
    # (cli/train.py: COMPILE_MIN_STEPS). Evaluation always runs the plain module.
    compile_encoder: bool = False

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
    """`lfs_aug`: the paper's LfS (+aug) row, random shift."""

    augmentation: str = "shift"


@PreTrainedConfig.register_subclass("lfs_jitter")
@dataclass
class LfsJitterConfig(LfsConfig):
    """`lfs_jitter`: random shift, then color jitter (the robustness experiments)."""

    augmentation: str = "jitter"


@PreTrainedConfig.register_subclass("lfs_overlay")
@dataclass
class LfsOverlayConfig(LfsConfig):
    """`lfs_overlay`: random shift, then a random overlay of out-of-domain images."""

    augmentation: str = "overlay"
