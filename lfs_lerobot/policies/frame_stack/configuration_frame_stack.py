"""The config base of the frame-stack policies (LfS and the pre-trained encoders): the shared defaults."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from lerobot.configs import NormalizationMode, PreTrainedConfig
from lerobot.optim import AdamConfig
from lerobot.utils.constants import OBS_STATE

from lfs_lerobot.policies.frame_stack.frames import frame_side

MIN_IMAGE_SIZE = 8  # the smallest square the policies' encoders accept with their crops


@dataclass
class FrameStackConfig(PreTrainedConfig):
    """Fields and LeRobot hooks shared by every frame-stack BC policy here. Not a policy type itself."""

    # The augmentations this family implements (the base: none, or the random shift).
    valid_augmentations: ClassVar[tuple[str, ...]] = ("none", "shift")
    # Frames per sample, oldest first, fused Flare-style in feature space.
    n_obs_steps: int = 3
    # The camera to use: "observation.images.<name>" or "<name>"; None: the first (often only) one.
    image_key: str | None = None
    # Side of the square frames the policy is built for: each frame is first center-cropped to a
    # square and resized to it (frame_stack/frames.py). None: the camera's shorter side, at most 256.
    image_size: int | None = None
    # Training-time augmentation; every one but "none" starts with the random shift.
    augmentation: str = "none"
    # Random shift: replicate-pad by this fraction of the side, then crop back (12 px at 256).
    shift_pad_fraction: float = 12 / 256
    # Width of each hidden layer of the MLP head.
    hidden_dim: int = 256
    # Hidden layers of the MLP head (Linear -> ReLU each), before its output Linear.
    num_hidden_layers: int = 3
    # Concatenate observation.state to the fused features (off in the paper: images only).
    use_state: bool = False
    # Adam learning rate (no weight decay, no gradient clipping: the paper's).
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
        if self.image_size is not None and self.image_size < MIN_IMAGE_SIZE:
            raise ValueError(f"image_size must be at least {MIN_IMAGE_SIZE} px, got {self.image_size}.")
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
        # A huge norm keeps LeRobot's gradient clipping inert: the paper clips none.
        return AdamConfig(lr=self.lr, weight_decay=0.0, grad_clip_norm=1e6)

    def get_scheduler_preset(self) -> None:
        return None

    def resolve_camera(self, image_keys: list[str]) -> str:
        """The camera this policy reads among `image_keys` (observation.images.<name>, in feature order)."""
        if not image_keys:
            raise ValueError("These policies need at least one image feature (observation.images.<camera>).")
        if self.image_key is None:
            return image_keys[0]
        key = self.image_key
        if not key.startswith("observation."):
            key = f"observation.images.{key}"
        if key not in image_keys:
            available = ", ".join(image_keys)
            raise ValueError(f"image_key '{self.image_key}' is not an input image; available: {available}.")
        return key

    def read_keys(self, features: dict) -> set[str]:
        """The observation features this policy consumes among a dataset's or an env's `features`
        (LeRobot's feature dicts, in their order): its camera, and observation.state with use_state."""
        cameras = [k for k in features if k.startswith("observation.images.")]
        return {self.resolve_camera(cameras)} | ({OBS_STATE} if self.use_state else set())

    @property
    def camera_key(self) -> str:
        return self.resolve_camera(list(self.image_features))

    @property
    def frame_side(self) -> int:
        """The side of the square frames the policy is built for (frame_stack/frames.py's rule)."""
        return frame_side(self.image_features[self.camera_key].shape, self.image_size)

    def validate_features(self) -> None:
        if self.use_state and self.robot_state_feature is None:
            raise ValueError("use_state=true needs an observation.state feature in the dataset.")
        # Only what the policy reads stays an input: the other cameras and states are neither normalized
        # by its processor nor listed in its config.json, so evaluation renders its camera alone.
        keep = self.read_keys(self.input_features)
        self.input_features = {k: f for k, f in self.input_features.items() if k in keep}
