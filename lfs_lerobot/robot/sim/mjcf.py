"""The twin's MJCF, generated in code from the xArm 7's public kinematic dimensions (no model files).

A 7-DoF serial arm with the xArm 7's link offsets (d1 267 mm, d3 293 mm, a3 52.5 mm, a4 77.5 mm,
d5 342.5 mm, a6 76 mm, d7 97 mm), alternating yaw/pitch joints, a two-finger parallel gripper, a
table whose top is the base frame's z = 0, and a static third-person camera. Arm links only look
like an arm (no collisions); fingers, table and the pick object collide. The reach scene adds a blue
target (visual only) and a red object held in the gripper; the pick scene a red octagonal prism.
"""

from __future__ import annotations

import numpy as np

# Positions along the tool (+z of link7, pointing down at home): finger pads, and the TCP at their tips.
PAD_CENTER, PAD_HALF_Z = 0.10, 0.025
TCP_Z = PAD_CENTER + PAD_HALF_Z
FINGER_RANGE = 0.045  # m per finger: 0 closed .. 0.045 open (9 cm between the pads)
PRISM_RADIUS, PRISM_HALF_HEIGHT = 0.022, 0.025
CAMERA_POS = (1.15, 0.55, 0.6)
CAMERA_LOOKAT = (0.45, 0.0, 0.08)
ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("finger_left", "finger_right")


def _vec(values) -> str:
    return " ".join(f"{v:.6g}" for v in np.ravel(values))


def _camera_xyaxes(pos, lookat) -> str:
    forward = np.subtract(lookat, pos)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return _vec(np.concatenate([right, np.cross(right, forward)]))


def _octagon_prism_vertices() -> str:
    angles = np.arange(8) * np.pi / 4 + np.pi / 8
    ring = np.stack([PRISM_RADIUS * np.cos(angles), PRISM_RADIUS * np.sin(angles)], axis=1)
    top = np.hstack([ring, np.full((8, 1), PRISM_HALF_HEIGHT)])
    bottom = np.hstack([ring, np.full((8, 1), -PRISM_HALF_HEIGHT)])
    return _vec(np.vstack([top, bottom]))


def _link(name: str, pos, axis, fromto, radius: float, inner: str, joint_range: float = np.pi) -> str:
    return f"""
<body name="{name}" pos="{_vec(pos)}" gravcomp="1">
  <joint name="{name.replace("link", "joint")}" axis="{_vec(axis)}"
         range="{-joint_range:.4f} {joint_range:.4f}"
         damping="2" armature="0.1"/>
  <geom type="capsule" fromto="{_vec(fromto)}" size="{radius}" material="arm" mass="1"
        contype="0" conaffinity="0"/>
  {inner}
</body>"""


def _gripper(task: str) -> str:
    held = ""
    if task == "reach":  # the red object held (locked) between the pads
        held = (
            f'<geom name="held_object" type="box" pos="0 0 {PAD_CENTER}" size="0.018 0.018 0.03" '
            'material="red" contype="0" conaffinity="0" mass="0.01"/>'
        )
    pad = (
        f'type="box" size="0.012 0.006 {PAD_HALF_Z}" material="finger" friction="1.5 0.02 0.001" mass="0.05"'
    )
    return f"""
<body name="hand" pos="0 0 0.0" gravcomp="1">
  <geom type="box" pos="0 0 0.03" size="0.03 0.055 0.02" material="arm"
        contype="0" conaffinity="0" mass="0.3"/>
  <site name="tcp" pos="0 0 {TCP_Z}" size="0.005" rgba="0 1 0 0"/>
  {held}
  <body name="finger_left_body" pos="0 0 0" gravcomp="1">
    <joint name="finger_left" type="slide" axis="0 1 0" range="0 {FINGER_RANGE}"
           damping="5" armature="0.01"/>
    <geom name="pad_left" pos="0 0.006 {PAD_CENTER}" {pad}/>
  </body>
  <body name="finger_right_body" pos="0 0 0" gravcomp="1">
    <joint name="finger_right" type="slide" axis="0 -1 0" range="0 {FINGER_RANGE}"
           damping="5" armature="0.01"/>
    <geom name="pad_right" pos="0 -0.006 {PAD_CENTER}" {pad}/>
  </body>
</body>"""


def _arm(task: str) -> str:
    # Zero pose: the arm straight up; the offsets are the xArm 7's (metres).
    link7 = _link("link7", (0.076, 0, 0.097), (0, 0, 1), (0, 0, -0.05, 0, 0, 0), 0.035, _gripper(task))
    link6 = _link("link6", (0, 0, 0), (0, 1, 0), (0, 0, 0, 0.076, 0, 0.06), 0.04, link7)
    link5 = _link("link5", (-0.0525, 0, 0.3425), (0, 0, 1), (0.0775, 0, -0.3425, 0, 0, 0), 0.045, link6)
    link4 = _link("link4", (0.0525, 0, 0.293), (0, 1, 0), (0, 0, 0, 0, 0, 0.05), 0.05, link5, 3.0)
    link3 = _link("link3", (0, 0, 0), (0, 0, 1), (0, 0, 0, 0.0525, 0, 0.293), 0.05, link4)
    link2 = _link("link2", (0, 0, 0), (0, 1, 0), (0, -0.06, 0, 0, 0.06, 0), 0.055, link3, 2.1)
    return _link("link1", (0, 0, 0.267), (0, 0, 1), (0, 0, -0.267, 0, 0, 0), 0.06, link2, 2 * np.pi)


def _task_objects(task: str) -> str:
    if task == "reach":
        return (
            '<body name="goal" mocap="true" pos="0.45 0 0.15">'
            '<geom type="sphere" size="0.025" material="blue" contype="0" conaffinity="0"/></body>'
        )
    return (
        f'<body name="object" pos="0.45 0 {PRISM_HALF_HEIGHT}"><freejoint name="object"/>'
        '<geom type="mesh" mesh="octagonal_prism" material="red" mass="0.05" friction="1.5 0.02 0.001" '
        'condim="4"/></body>'
    )


def build_mjcf(task: str, image_size: int, timestep: float = 0.002) -> str:
    actuators = (
        "\n".join(
            f'<position name="{j}" joint="{j}" kp="8000" kv="200" ctrlrange="-6.3 6.3"/>' for j in ARM_JOINTS
        )
        + "\n"
        + "\n".join(
            f'<position name="{j}" joint="{j}" kp="300" kv="10" ctrlrange="0 {FINGER_RANGE}" '
            'forcerange="-25 25"/>'
            for j in FINGER_JOINTS
        )
    )
    size = max(int(image_size), 64)
    return f"""
<mujoco model="xarm7_twin">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep}" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <visual><global offwidth="{size}" offheight="{size}"/><quality shadowsize="1024"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".55 .45 .35" rgb2=".5 .4 .3"
             width="64" height="64"/>
    <material name="table" texture="grid" texrepeat="6 6"/>
    <material name="arm" rgba=".85 .85 .88 1"/>
    <material name="finger" rgba=".2 .2 .22 1"/>
    <material name="red" rgba=".85 .1 .1 1"/>
    <material name="blue" rgba=".1 .25 .9 1"/>
    <mesh name="octagonal_prism" vertex="{_octagon_prism_vertices()}"/>
  </asset>
  <worldbody>
    <light pos="0.6 0.3 1.5" dir="-0.2 -0.1 -1" diffuse=".8 .8 .8"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.1" rgba=".3 .3 .32 1"/>
    <geom name="table" type="box" pos="0.35 0 -0.02" size="0.6 0.6 0.02" material="table"
          friction="1 0.02 0.001"/>
    <geom name="base" type="cylinder" pos="0 0 0.06" size="0.065 0.06" material="arm"
          contype="0" conaffinity="0"/>
    <camera name="front" pos="{_vec(CAMERA_POS)}" fovy="50"
            xyaxes="{_camera_xyaxes(CAMERA_POS, CAMERA_LOOKAT)}"/>
    {_arm(task)}
    {_task_objects(task)}
  </worldbody>
  <contact><exclude body1="finger_left_body" body2="finger_right_body"/></contact>
  <actuator>
{actuators}
  </actuator>
</mujoco>"""
