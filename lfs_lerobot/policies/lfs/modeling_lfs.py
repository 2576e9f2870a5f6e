"""The paper's LfS behavior-cloning model (Hansen et al. 2023, appendix "Behavior Cloning").

    observation.images.<camera>    (B, T, 3, H, W) floats in [0, 1]; T = n_obs_steps, oldest first
      | random shift (training; every augmentation but "none"): replicate-pad by
      |   round(H * shift_pad_fraction) px (12 at 256), crop back at a random offset, one draw per
      |   sample shared by its T frames
      | center crop to C = round(H * crop_fraction) (224 at 256)
      | training, "jitter": color jitter; "overlay": blend with an out-of-domain image
      v                            (B, T, 3, C, C)
      | ConvNet on each of the B*T frames: num_conv_layers x [Conv2d 3x3 stride 2 pad 1 ->
      |   BatchNorm2d -> ReLU] (num_filters channels), flatten
      v                            (B, T, D); D = num_filters * ceil(C / 2^num_conv_layers)^2 (1568 at 224)
      | Flare fusion: concat(e[1] - e[0], ..., e[T-1] - e[T-2], e[T-1])
      v                            (B, T * D)
      | MLP head: num_hidden_layers x [Linear hidden_dim -> ReLU] -> Linear
      v
    action                         (B, A), trained by MSE on the demonstrations' actions

In evaluation there is no shift, jitter or overlay, and the policy sees one frame per step: it keeps
the features of the last T frames (the first one repeated at an episode start, so the differences
are zero). Defaults: configuration_lfs.py. Here: the ConvNet and the crop / jitter / overlay step;
the shift, Flare fusion, the MLP head and the loss are the frame-stack base that the pre-trained-encoder
policies share (policies/frame_stack/); the augmentations themselves are policies/augment.py.
"""

from __future__ import annotations

import torch
from torch import nn

from lfs_lerobot.policies.augment import (
    center_crop,
    channels_last_frames,
    color_jitter,
    overlay_images,
    random_overlay,
    shift_and_crop,
)
from lfs_lerobot.policies.frame_stack.modeling_frame_stack import FrameStackPolicy
from lfs_lerobot.policies.lfs.configuration_lfs import (
    LfsAugConfig,
    LfsConfig,
    LfsJitterConfig,
    LfsOverlayConfig,
)


class ConvNetEncoder(nn.Module):
    """The paper's shallow ConvNet, trained from scratch: (N, 3, S, S) in [0, 1] -> (N, out_dim)."""

    def __init__(self, image_size: int, num_layers: int = 5, num_filters: int = 32, in_channels: int = 3):
        super().__init__()
        layers: list[nn.Module] = []
        for i in range(num_layers):
            layers += [
                nn.Conv2d(in_channels if i == 0 else num_filters, num_filters, 3, stride=2, padding=1),
                nn.BatchNorm2d(num_filters),
                nn.ReLU(inplace=True),
            ]
        self.net = nn.Sequential(*layers, nn.Flatten())
        side = image_size
        for _ in range(num_layers):
            side = (side + 1) // 2  # (side + 2*1 - 3) // 2 + 1
        self.out_dim = num_filters * side * side

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.net(images - 0.5)  # centred on 0, as in DrQ(-v2)


class LfsPolicy(FrameStackPolicy):
    config_class = LfsConfig
    name = "lfs"

    def __init__(self, config: LfsConfig, dataset_stats=None, **kwargs):
        super().__init__(config)
        self.crop_size = round(self.side * config.crop_fraction)
        self._overlays: torch.Tensor | None = None  # overlay bank on the batch's device, not saved
        self.encoder = ConvNetEncoder(self.crop_size, config.num_conv_layers, config.num_filters)
        self.build_head(self.encoder.out_dim)
        # (compiled ConvNet, the batch size it was compiled for), made at the first training batch;
        # kept out of the module tree: it shares the encoder's parameters and is never saved.
        self.__dict__["_compiled"] = None

    def encode(self, stack: torch.Tensor) -> torch.Tensor:
        """(B, T, 3, C, C) -> (B, T, D); in training with `compile_encoder`, through the compiled ConvNet.
        A batch of another size (the last, partial one of an epoch) runs the plain module rather than
        paying for a recompile."""
        if not (self.training and self.config.compile_encoder):
            return super().encode(stack)
        b, t = stack.shape[:2]
        if self._compiled is None:
            self.__dict__["_compiled"] = (torch.compile(self.encoder, dynamic=False), b)
        compiled, batch_size = self._compiled
        encoder = compiled if b == batch_size else self.encoder
        return encoder(stack.flatten(0, 1)).view(b, t, -1)

    def augment(self, stack: torch.Tensor) -> torch.Tensor:
        """Random shift and center crop in one copy, into channels-last frames (the ConvNet's fast
        layout); the same pixels as `prepare(random_shift(stack))`."""
        if self.training and self.shift_pad:
            return self.photometric(shift_and_crop(stack, self.shift_pad, self.crop_size))
        return self.prepare(stack)

    def prepare(self, stack: torch.Tensor) -> torch.Tensor:
        """(B, T, 3, H, W) -> (B, T, 3, C, C) channels-last frames: the center crop, then (training)
        jitter or overlay."""
        return self.photometric(channels_last_frames(center_crop(stack, self.crop_size)))

    def photometric(self, stack: torch.Tensor) -> torch.Tensor:
        """Color jitter or random overlay in training (per the config's augmentation); else as is."""
        cfg = self.config
        # Photometric ops after the crop: fewer pixels, and the overlay matches the encoder's input.
        if not self.training:
            return stack
        if cfg.augmentation == "jitter":
            stack = color_jitter(stack, cfg.jitter_brightness, cfg.jitter_contrast, cfg.jitter_saturation,
                                 cfg.jitter_hue)
        elif cfg.augmentation == "overlay":
            stack = random_overlay(stack, self.overlay_bank(stack.device), cfg.overlay_alpha)
        return stack

    def overlay_bank(self, device: torch.device) -> torch.Tensor:
        """(N, 3, crop, crop) uint8 overlay images, loaded on first use and kept on `device`."""
        if self._overlays is None or self._overlays.device != device:
            bank = overlay_images(self.config.overlay_dir, self.crop_size, self.crop_size,
                                  self.config.overlay_max_images)
            self._overlays = bank.to(device)
        return self._overlays


class LfsAugPolicy(LfsPolicy):
    config_class = LfsAugConfig
    name = "lfs_aug"


class LfsJitterPolicy(LfsPolicy):
    config_class = LfsJitterConfig
    name = "lfs_jitter"


class LfsOverlayPolicy(LfsPolicy):
    config_class = LfsOverlayConfig
    name = "lfs_overlay"
