"""The frame-stack policy: encoder per frame -> Flare fusion -> MLP head, MSE on actions (see __init__)."""

from __future__ import annotations

from collections import deque

import torch
import torch.nn.functional as F
from lerobot.policies import PreTrainedPolicy
from lerobot.utils.constants import ACTION, OBS_STATE
from torch import nn

from lfs_lerobot.policies.augment import random_shift
from lfs_lerobot.policies.frame_stack.configuration_frame_stack import FrameStackConfig


def flare_fuse(features: torch.Tensor) -> torch.Tensor:
    """(B, T, D), oldest first -> (B, T*D): concat(e[1]-e[0], ..., e[T-1]-e[T-2], e[T-1]).

    For T=3: concat(e[t-1] - e[t-2], e[t] - e[t-1], e[t]). Repeating the first frame at an episode
    start makes the differences zero.
    """
    diffs = features[:, 1:] - features[:, :-1]
    return torch.cat([diffs.flatten(1), features[:, -1]], dim=1)


def mlp_head(in_dim: int, hidden_dim: int, num_hidden_layers: int, out_dim: int) -> nn.Sequential:
    """`num_hidden_layers` x [Linear -> ReLU], then Linear to `out_dim`."""
    layers: list[nn.Module] = []
    for i in range(num_hidden_layers):
        layers += [nn.Linear(in_dim if i == 0 else hidden_dim, hidden_dim), nn.ReLU(inplace=True)]
    layers.append(nn.Linear(hidden_dim, out_dim))
    return nn.Sequential(*layers)


class FrameStackPolicy(PreTrainedPolicy):
    """`encoder` per frame -> Flare fusion -> `input_norm` -> MLP `head`, MSE on actions; in evaluation
    it keeps its own frame history.

    Subclasses build `self.encoder` and call `build_head`; `prepare` is their deterministic image step.
    """

    config_class = FrameStackConfig  # LeRobot requires both on every subclass; this base is not a type
    name = "frame_stack"

    def __init__(self, config: FrameStackConfig):
        super().__init__(config)
        config.validate_features()
        self.config = config
        self.camera_key = config.camera_key
        self.side = config.frame_side  # frames arrive squared by the preprocessor (frames.py)
        self.shift_pad = round(self.side * config.shift_pad_fraction) if config.augmentation != "none" else 0
        self.reset()

    def build_head(self, feature_dim: int, input_norm: bool = False) -> None:
        """The MLP head on the fused stack (+ state); `input_norm`: BatchNorm1d on its input."""
        cfg = self.config
        state_dim = cfg.robot_state_feature.shape[0] if cfg.use_state else 0
        fused_dim = cfg.n_obs_steps * feature_dim + state_dim
        self.input_norm = nn.BatchNorm1d(fused_dim) if input_norm else nn.Identity()
        self.head = mlp_head(fused_dim, cfg.hidden_dim, cfg.num_hidden_layers, cfg.action_feature.shape[0])

    def get_optim_params(self):
        return [p for p in self.parameters() if p.requires_grad]

    def reset(self) -> None:
        """Called at every evaluation episode start: forget the frame history."""
        self._history: deque[torch.Tensor] = deque(maxlen=self.config.n_obs_steps)

    def prepare(self, stack: torch.Tensor) -> torch.Tensor:
        return stack

    def augment(self, stack: torch.Tensor) -> torch.Tensor:
        """(B, T, C, H, W) -> the encoder's input frames; random only in training."""
        if self.training and self.shift_pad:
            stack = random_shift(stack, self.shift_pad)
        return self.prepare(stack)

    def encode(self, stack: torch.Tensor) -> torch.Tensor:
        """(B, T, C, H, W) prepared frames -> (B, T, D) per-frame features."""
        b, t = stack.shape[:2]
        return self.encoder(stack.flatten(0, 1)).view(b, t, -1)

    def features(self, batch: dict) -> torch.Tensor:
        """(B, T, D) features of the batch's stacked frames (B, T, C, H, W), or of one frame repeated."""
        stack = batch[self.camera_key]
        if stack.dim() == 4:  # a single frame: repeat it (differences are zero)
            stack = stack[:, None].expand(-1, self.config.n_obs_steps, -1, -1, -1)
        return self.encode(self.augment(stack))

    def _act(self, features: torch.Tensor, batch: dict) -> torch.Tensor:
        fused = flare_fuse(features)
        if self.config.use_state:
            state = batch[OBS_STATE]
            fused = torch.cat([fused, state[:, -1] if state.dim() == 3 else state], dim=1)
        norm = self.input_norm
        if isinstance(norm, nn.BatchNorm1d) and self.training and fused.shape[0] == 1:
            # Batch statistics of one sample are undefined (a last, partial batch of 1): running stats.
            return self.head(F.batch_norm(fused, norm.running_mean, norm.running_var, norm.weight,
                                          norm.bias, False, 0.0, norm.eps))
        return self.head(norm(fused))

    def predict(self, batch: dict) -> torch.Tensor:
        """Actions (B, A) from stacked frames (B, T, C, H, W), or one frame (B, C, H, W) repeated."""
        return self._act(self.features(batch), batch)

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
