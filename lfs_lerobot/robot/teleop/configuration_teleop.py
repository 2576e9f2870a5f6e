"""TeleoperatorConfigs `spacemouse` and `scripted` (import = registration; no device SDK is loaded)."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.teleoperators.config import TeleoperatorConfig


@TeleoperatorConfig.register_subclass("spacemouse")
@dataclass(kw_only=True)
class SpaceMouseConfig(TeleoperatorConfig):
    """3Dconnexion SpaceMouse: translations -> delta_x/y/z; left button closes, right button opens."""

    deadzone: float = 0.1  # |axis| below this reads as 0 (the puck never rests at exactly 0)
    gain: float = 1.0  # delta = gain * axis, clipped to [-1, 1]
    # Axis signs mapping the puck's frame onto the robot base frame (operator facing the robot).
    signs: tuple[float, float, float] = (1.0, 1.0, 1.0)
    device: str | None = None  # pyspacemouse device name; None: the first one found


@TeleoperatorConfig.register_subclass("scripted")
@dataclass(kw_only=True)
class ScriptedTeleopConfig(TeleoperatorConfig):
    """The twin's privileged demonstrator (xarm_sim only): toward the target, with noise on the deltas."""

    noise: float = 0.1  # std of the Gaussian noise on each delta (action units)
    gain: float = 1.0  # delta = gain * error / step_size before clipping to [-1, 1]
    seed: int = 0
