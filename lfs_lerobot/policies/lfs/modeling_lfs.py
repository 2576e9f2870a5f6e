"""LfS behavior-cloning policy: ConvNet per frame -> Flare fusion -> MLP head, MSE on actions."""

from __future__ import annotations

from collections import deque

import torch
from lerobot.policies import PreTrainedPolicy
from lerobot.utils.constants import ACTION, OBS_STATE
from torch import nn

from lfs_lerobot.encoders.convnet import ConvNetEncoder
from lfs_lerobot.policies.augment import (
    center_crop,
    color_jitter,
    overlay_images,
    random_overlay,
    random_shift,
)
from lfs_lerobot.policies.flare import flare_fuse
from lfs_lerobot.policies.lfs.configuration_lfs import (
    LfsAugConfig,
    LfsConfig,
    LfsJitterConfig,
    LfsOverlayConfig,
)


def mlp_head(in_dim: int, hidden_dim: int, num_hidden_layers: int, out_dim: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(num_hidden_layers):
        layers += [nn.Linear(in_dim if i == 0 else hidden_dim, hidden_dim), nn.ReLU(inplace=True)]
    layers.append(nn.Linear(hidden_dim, out_dim))
    return nn.Sequential(*layers)


class LfsPolicy(PreTrainedPolicy):
    config_class = LfsConfig
    name = "lfs"

    def __init__(self, config: LfsConfig, dataset_stats=None, **kwargs):
        super().__init__(config)
        config.validate_features()
        self.config = config
        self.camera_key = config.camera_key
        side = config.image_features[self.camera_key].shape[-1]
        self.crop_size = round(side * config.crop_fraction)
        self.shift_pad = round(side * config.shift_pad_fraction) if config.augmentation != "none" else 0
        self._overlays: torch.Tensor | None = None  # overlay bank on the batch's device, not saved
        self.encoder = ConvNetEncoder(self.crop_size, config.num_conv_layers, config.num_filters)
        state_dim = config.robot_state_feature.shape[0] if config.use_state else 0
        fused_dim = config.n_obs_steps * self.encoder.out_dim + state_dim
        self.head = mlp_head(fused_dim, config.hidden_dim, config.num_hidden_layers,
                             config.action_feature.shape[0])
        self.reset()

    def get_optim_params(self):
        return self.parameters()

    def reset(self) -> None:
        """Called at every evaluation episode start: forget the frame history."""
        self._history: deque[torch.Tensor] = deque(maxlen=self.config.n_obs_steps)

    def augment(self, stack: torch.Tensor) -> torch.Tensor:
        """(B, T, C, H, W) -> the encoder's input frames; random only in training."""
        if not self.training:
            return center_crop(stack, self.crop_size)
        cfg = self.config
        # Photometric ops after the crop: fewer pixels, and the overlay matches the encoder's input.
        stack = center_crop(random_shift(stack, self.shift_pad), self.crop_size)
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

    def encode(self, stack: torch.Tensor) -> torch.Tensor:
        """(B, T, C, H, W) preprocessed frames -> (B, T, D) per-frame features."""
        b, t = stack.shape[:2]
        return self.encoder(stack.flatten(0, 1)).view(b, t, -1)

    def _act(self, features: torch.Tensor, batch: dict) -> torch.Tensor:
        fused = flare_fuse(features)
        if self.config.use_state:
            state = batch[OBS_STATE]
            fused = torch.cat([fused, state[:, -1] if state.dim() == 3 else state], dim=1)
        return self.head(fused)

    def predict(self, batch: dict) -> torch.Tensor:
        """Actions (B, A) from stacked frames (B, T, C, H, W), or one frame (B, C, H, W) repeated."""
        stack = batch[self.camera_key]
        if stack.dim() == 4:  # a single frame: repeat it (differences are zero)
            stack = stack[:, None].expand(-1, self.config.n_obs_steps, -1, -1, -1)
        return self._act(self.encode(self.augment(stack)), batch)

    def forward(self, batch: dict, reduction: str = "mean") -> tuple[torch.Tensor, dict]:
        pred = self.predict(batch)
        target = batch[ACTION]
        loss = ((pred - target) ** 2).mean(dim=-1)
        if reduction == "none":
            return loss, {}
        loss = loss.mean()
        return loss, {"mse": loss.item()}

    @torch.no_grad()
    def select_action(self, batch: dict, **kwargs) -> torch.Tensor:
        frames = batch[self.camera_key]  # (B, C, H, W): LeRobot's eval does not stack frames
        feature = self.encode(self.augment(frames[:, None]))[:, 0]
        if not self._history:
            self._history.extend([feature] * self.config.n_obs_steps)
        else:
            self._history.append(feature)
        return self._act(torch.stack(list(self._history), dim=1), batch)

    def predict_action_chunk(self, batch: dict, **kwargs) -> torch.Tensor:
        return self.select_action(batch)[:, None]


class LfsAugPolicy(LfsPolicy):
    config_class = LfsAugConfig
    name = "lfs_aug"


class LfsJitterPolicy(LfsPolicy):
    config_class = LfsJitterConfig
    name = "lfs_jitter"


class LfsOverlayPolicy(LfsPolicy):
    config_class = LfsOverlayConfig
    name = "lfs_overlay"
