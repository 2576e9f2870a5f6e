"""The twin's physics: MuJoCo scene, end-effector position control by damped-least-squares IK, and
the task state the success detectors and the scripted teleoperator read (privileged, never policy input).

A command is an end-effector target position (already through the safety layer) and a gripper
command; the tool keeps pointing straight down. The IK runs on a scratch copy of the state, its joint
solution goes to the joints' position servos, and physics runs for one control period.
"""

from __future__ import annotations

import mujoco
import numpy as np

from lfs_lerobot.robot.sim.mjcf import (
    ARM_JOINTS,
    FINGER_JOINTS,
    FINGER_RANGE,
    PRISM_HALF_HEIGHT,
    build_mjcf,
)

# Tool pointing down (link7's +z = world -z), fingers closing along the world y axis.
TOOL_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
REST_POSTURE = np.array([0.0, 0.3, 0.0, 1.2, 0.0, 1.6, 0.0])  # elbow up, wrist down: the IK's null-space pull
HELD_OPENING = 0.018  # m per finger around the held reach object


_TOOL_DOWN_QUAT = np.zeros(4)
mujoco.mju_mat2Quat(_TOOL_DOWN_QUAT, TOOL_DOWN.ravel())


def _rotation_error(xmat: np.ndarray) -> np.ndarray:
    """World-frame rotation vector from the current tool orientation to tool-down (exact up to 180 deg)."""
    current, inverse, error, rotvec = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(3)
    mujoco.mju_mat2Quat(current, np.asarray(xmat, np.float64).ravel())
    mujoco.mju_negQuat(inverse, current)
    mujoco.mju_mulQuat(error, _TOOL_DOWN_QUAT, inverse)
    if error[0] < 0:  # the shorter way round
        error *= -1
    mujoco.mju_quat2Vel(rotvec, error, 1.0)
    return rotvec


class XarmWorld:
    def __init__(self, task: str, image_size: int, camera: str = "front", control_dt: float = 0.1):
        self.task = task
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(task, image_size))
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)
        self.substeps = max(1, round(control_dt / self.model.opt.timestep))
        self.image_size = image_size
        self.camera = camera
        self._arm_qpos = np.array([self.model.joint(j).qposadr[0] for j in ARM_JOINTS])
        self._arm_dof = np.array([self.model.joint(j).dofadr[0] for j in ARM_JOINTS])
        self._finger_qpos = np.array([self.model.joint(j).qposadr[0] for j in FINGER_JOINTS])
        self._tcp = self.model.site("tcp").id
        self._renderer: mujoco.Renderer | None = None
        self.goal = np.zeros(3)
        self._gripper_target = FINGER_RANGE

    # ------------------------------------------------------------------ state (privileged)

    def ee_pos(self) -> np.ndarray:
        return self.data.site_xpos[self._tcp].copy()

    def gripper_opening(self) -> float:
        """0 closed .. 1 fully open (the mean finger position over its range)."""
        return float(np.mean(self.data.qpos[self._finger_qpos]) / FINGER_RANGE)

    def object_pos(self) -> np.ndarray:
        return self.data.body("object").xpos.copy()

    def object_height(self) -> float:
        """The pick object's bottom above the table (m)."""
        return float(self.object_pos()[2] - PRISM_HALF_HEIGHT)

    # ------------------------------------------------------------------ episodes

    def reset(self, home: np.ndarray, rng: np.random.Generator, goal_box: tuple, object_box: tuple) -> None:
        mujoco.mj_resetData(self.model, self.data)
        q = self.solve_ik(np.asarray(home, float), REST_POSTURE, iterations=200)
        self.data.qpos[self._arm_qpos] = q
        self.data.ctrl[: len(ARM_JOINTS)] = q
        opening = HELD_OPENING if self.task == "reach" else FINGER_RANGE
        self.data.qpos[self._finger_qpos] = opening
        self.data.ctrl[len(ARM_JOINTS) :] = opening
        self._gripper_target = opening
        if self.task == "reach":
            self.goal = rng.uniform(goal_box[0], goal_box[1])
            self.data.mocap_pos[0] = self.goal
        else:
            xy = rng.uniform(object_box[0][:2], object_box[1][:2])
            yaw = rng.uniform(0, np.pi / 4)  # the octagon repeats every 45 degrees
            adr = self.model.joint("object").qposadr[0]
            self.data.qpos[adr : adr + 3] = [xy[0], xy[1], PRISM_HALF_HEIGHT + 1e-4]
            self.data.qpos[adr + 3 : adr + 7] = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
        mujoco.mj_forward(self.model, self.data)

    def step(self, target: np.ndarray, gripper: str | None) -> None:
        """One control period toward end-effector `target`; gripper: close, open, stay or None (locked)."""
        q_now = self.data.qpos[self._arm_qpos].copy()
        q_goal = self.solve_ik(np.asarray(target, float), q_now)
        if gripper == "close":
            self._gripper_target = 0.0
        elif gripper == "open":
            self._gripper_target = FINGER_RANGE
        q_start = self.data.ctrl[: len(ARM_JOINTS)].copy()
        self.data.ctrl[len(ARM_JOINTS) :] = self._gripper_target
        ramp = max(1, self.substeps // 5)  # a smooth servo target over the first fifth of the period
        for i in range(self.substeps):
            alpha = min(1.0, (i + 1) / ramp)
            self.data.ctrl[: len(ARM_JOINTS)] = q_start + alpha * (q_goal - q_start)
            mujoco.mj_step(self.model, self.data)

    def solve_ik(self, target: np.ndarray, q_init: np.ndarray, iterations: int = 30) -> np.ndarray:
        """Joint angles putting the TCP at `target`, tool down (damped least squares, null-space pull)."""
        d = self._scratch
        d.qpos[:] = self.data.qpos
        d.qpos[self._arm_qpos] = q_init
        jacp, jacr = np.zeros((3, self.model.nv)), np.zeros((3, self.model.nv))
        damping = 1e-2
        for _ in range(iterations):
            mujoco.mj_kinematics(self.model, d)
            mujoco.mj_comPos(self.model, d)
            pos_err = target - d.site_xpos[self._tcp]
            rot_err = _rotation_error(d.site_xmat[self._tcp])
            err = np.concatenate([pos_err, rot_err])
            if np.linalg.norm(pos_err) < 1e-4 and np.linalg.norm(rot_err) < 1e-3:
                break
            mujoco.mj_jacSite(self.model, d, jacp, jacr, self._tcp)
            jac = np.vstack([jacp, jacr])[:, self._arm_dof]
            jjt = jac @ jac.T + damping * np.eye(6)
            dq = jac.T @ np.linalg.solve(jjt, err)
            null = np.eye(len(ARM_JOINTS)) - np.linalg.pinv(jac) @ jac
            q = d.qpos[self._arm_qpos]
            dq += null @ (0.1 * (REST_POSTURE - q))
            step = np.linalg.norm(dq)
            if step > 0.3:
                dq *= 0.3 / step
            d.qpos[self._arm_qpos] = q + dq
        return d.qpos[self._arm_qpos].copy()

    # ------------------------------------------------------------------ camera

    def render(self) -> np.ndarray:
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.image_size, self.image_size)
        self._renderer.update_scene(self.data, camera=self.camera)
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
