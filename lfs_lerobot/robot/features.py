"""The one feature definition shared by the real xArm, its twin, the twin's gym env and the teleops.

Actions are end-effector position deltas in [-1, 1] (scaled by the robot's `step_size` metres) with
exactly the keys LeRobot's `keyboard_ee` and `gamepad` emit, so those drive the arm unchanged; pick
adds `gripper` in their convention (0 close, 1 stay, 2 open). Reach has no gripper action: the
gripper stays locked closed on the held object. Observations are the end-effector position (m) and
the gripper opening (0 closed .. 1 open) as `observation.state`, and one square camera image.
"""

from __future__ import annotations

from typing import Literal

import cv2
import numpy as np

from lfs_lerobot.robot.safety import SafetyError

TASKS = ("reach", "pick")
DELTA_KEYS = ("delta_x", "delta_y", "delta_z")
GRIPPER_KEY = "gripper"
STATE_KEYS = ("ee_x", "ee_y", "ee_z", "gripper_pos")
TASK_DESCRIPTIONS = {
    "reach": "Move the end-effector holding the red object to the blue target.",
    "pick": "Pick up the red octagonal prism and lift it.",
}
# keyboard_ee / gamepad gripper values: 0 close, 1 stay, 2 open (thresholds halfway between them).
GRIPPER_CLOSE, GRIPPER_STAY, GRIPPER_OPEN = 0.0, 1.0, 2.0


def check_task(task: str) -> str:
    if task not in TASKS:
        raise ValueError(f"Unknown xArm task '{task}'. Valid tasks: {', '.join(TASKS)}.")
    return task


def action_keys(task: str) -> tuple[str, ...]:
    return DELTA_KEYS + ((GRIPPER_KEY,) if check_task(task) == "pick" else ())


def action_features(task: str) -> dict[str, type]:
    return dict.fromkeys(action_keys(task), float)


def observation_features(camera: str, image_size: int) -> dict[str, type | tuple[int, int, int]]:
    # Exactly-`float` values become observation.state (in this order); the 3-tuple an image.
    return {**dict.fromkeys(STATE_KEYS, float), camera: (image_size, image_size, 3)}


def gripper_command(value: float) -> Literal["close", "stay", "open"]:
    """A teleop's or policy's (continuous) gripper value -> a discrete command."""
    if not np.isfinite(value):
        raise SafetyError(
            f"Refusing gripper action {value}: it must be a finite number; no command was sent."
        )
    if value < 0.5:
        return "close"
    return "open" if value > 1.5 else "stay"


def action_deltas(action: dict, task: str) -> tuple[np.ndarray, float | None]:
    """The action dict -> (xyz deltas in [-1, 1] units, gripper value or None); missing keys fail clearly."""
    missing = [k for k in action_keys(task) if k not in action]
    if missing:
        raise KeyError(
            f"The {task} action needs keys {', '.join(action_keys(task))}; missing {', '.join(missing)} "
            f"(got {', '.join(action) or 'none'})."
        )
    delta = np.array([float(action[k]) for k in DELTA_KEYS], np.float64)
    gripper = float(action[GRIPPER_KEY]) if task == "pick" else None
    return delta, gripper


def square_image(image: np.ndarray, size: int) -> np.ndarray:
    """Center-crop a camera frame to a square and resize it to `size` (what the policies see)."""
    h, w = image.shape[:2]
    side = min(h, w)
    top, left = (h - side) // 2, (w - side) // 2
    crop = image[top : top + side, left : left + side]
    if side != size:
        crop = cv2.resize(crop, (size, size), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(crop, dtype=np.uint8)
