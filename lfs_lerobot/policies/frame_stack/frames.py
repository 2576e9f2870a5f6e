"""Camera frames of any size and aspect ratio -> the square frames every policy here is built for.

The rule, the same in training, in `lerobot-eval` and on the robot (it is a step of the policy's saved
preprocessor, and the feature cache embeds frames through it): center-crop the frame to a square of
its shorter side, then resize that square to the policy's side (bilinear, antialiased) -- a 480x640
camera keeps its central 480x480. The side is the policy's `image_size` field, or by default the
camera's shorter side, at most 256 (the paper's): square frames at or below 256 px are left as they
are. Then each policy's own pipeline follows (LfS: random shift, 0.875 center crop; the pre-trained
encoders: resize 256, crop 224).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
import torch.nn.functional as F
from lerobot.configs.types import PipelineFeatureType, PolicyFeature
from lerobot.processor import ObservationProcessorStep, ProcessorStepRegistry

DEFAULT_MAX_SIDE = 256


def frame_side(shape: tuple[int, ...], image_size: int | None = None) -> int:
    """The square side a camera whose policy feature has `shape` (C, H, W) is brought to."""
    if image_size is not None:
        return int(image_size)
    return min(shape[-2], shape[-1], DEFAULT_MAX_SIDE)


def square_frames(images: torch.Tensor, side: int) -> torch.Tensor:
    """(..., C, H, W) floats -> (..., C, side, side): center-crop to a square, resize to `side`."""
    h, w = images.shape[-2:]
    short = min(h, w)
    if h != w:
        top, left = (h - short) // 2, (w - short) // 2
        images = images[..., top : top + short, left : left + short]
    if short == side:
        return images
    lead = images.shape[:-3]
    flat = images.reshape(-1, *images.shape[-3:])
    dtype = flat.dtype
    resized = F.interpolate(flat.float(), size=(side, side), mode="bilinear", align_corners=False,
                            antialias=side < short)
    return resized.clamp(0.0, 1.0).to(dtype).reshape(*lead, images.shape[-3], side, side)


@ProcessorStepRegistry.register("lfs_square_frames")
@dataclass
class SquareFramesProcessorStep(ObservationProcessorStep):
    """Brings `keys` (the policy's camera) to `side` x `side` by `square_frames`; other keys pass."""

    keys: list[str]
    side: int

    def observation(self, observation: dict) -> dict:
        out = dict(observation)
        for key in self.keys:
            if key in out and isinstance(out[key], torch.Tensor):
                out[key] = square_frames(out[key], self.side)
        return out

    def get_config(self) -> dict[str, Any]:
        return {"keys": list(self.keys), "side": self.side}

    def transform_features(
        self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]
    ) -> dict[PipelineFeatureType, dict[str, PolicyFeature]]:
        observations = features.get(PipelineFeatureType.OBSERVATION, {})
        for key in self.keys:
            if key in observations:
                feature = observations[key]
                observations[key] = PolicyFeature(type=feature.type,
                                                  shape=(feature.shape[0], self.side, self.side))
        return features
