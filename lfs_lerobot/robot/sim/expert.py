"""A privileged scripted demonstrator for the twin: moves toward the target using the true state.

It outputs what a teleoperator would (`delta_*` in [-1, 1], `gripper` 0 close / 1 stay / 2 open) plus
Gaussian noise on the deltas, so demonstrations are varied like human ones. Pick: above the object,
down, close, wait for the fingers to settle, lift.
"""

from __future__ import annotations

import numpy as np

from lfs_lerobot.robot.features import GRIPPER_CLOSE, GRIPPER_OPEN, GRIPPER_STAY

APPROACH_HEIGHT = 0.06  # m above the grasp height while still moving sideways
GRASP_HEIGHT = 0.008  # TCP (fingertips) height when closing
LIFT_HEIGHT = 0.22
XY_TOLERANCE = 0.008
CLOSE_STEPS = 4  # commands with the gripper closing before lifting


class ScriptedExpert:
    def __init__(self, noise: float = 0.1, gain: float = 1.0, seed: int | None = None):
        self.noise, self.gain = noise, gain
        self.rng = np.random.default_rng(seed)
        self.reset()

    def reset(self) -> None:
        self._closing = 0

    def act(self, twin) -> dict[str, float]:
        world, step = twin.world, twin.config.step_size
        ee = world.ee_pos()
        gripper = GRIPPER_STAY
        if twin.config.task == "reach":
            target = world.goal
        else:
            obj = world.object_pos()
            xy_err = np.linalg.norm(obj[:2] - ee[:2])
            if self._closing >= CLOSE_STEPS:  # grasped: lift
                target, gripper = np.array([ee[0], ee[1], LIFT_HEIGHT]), GRIPPER_CLOSE
            elif self._closing > 0 or (xy_err < XY_TOLERANCE and ee[2] < GRASP_HEIGHT + 0.006):
                target, gripper = np.array([obj[0], obj[1], GRASP_HEIGHT]), GRIPPER_CLOSE
                self._closing += 1
            else:
                height = GRASP_HEIGHT if xy_err < 2 * XY_TOLERANCE else GRASP_HEIGHT + APPROACH_HEIGHT
                target, gripper = np.array([obj[0], obj[1], height]), GRIPPER_OPEN
        delta = self.gain * (np.asarray(target) - ee) / step
        delta = np.clip(delta + self.rng.normal(0.0, self.noise, 3), -1.0, 1.0)
        return {
            "delta_x": float(delta[0]),
            "delta_y": float(delta[1]),
            "delta_z": float(delta[2]),
            "gripper": float(gripper),
        }


def unperturbed_actor(gain: float = 1.0):
    """`act(env)` and `reset(env)` of the demonstrator without its noise, on the twin's gym env
    (`XarmSimEnv`): the twin's oracle for `true_state_episodes`, as a simulator's oracle is run
    unperturbed on a policy's evaluation seeds."""
    expert = ScriptedExpert(noise=0.0, gain=gain)

    def act(env) -> np.ndarray:
        command = expert.act(env.twin)
        return np.array([command[k] for k in env.keys], np.float32)

    def reset(env) -> None:
        expert.reset()

    return act, reset
