# The real UFACTORY xArm 7 with its gripper and a static third-person Intel RealSense (the paper's setup).
# Site-specific: edit ip, the camera serial, the workspace box and home for your cell before connecting.
# Positions are metres in the robot base frame; set the TCP offset in xArm Studio to the fingertips,
# so table_z + min_clearance is where the fingertips stop.
description: "UFACTORY xArm 7 + gripper, static third-person RealSense, end-effector delta control at 10 Hz"
type: xarm                # LeRobot RobotConfig type (lfs_lerobot/robot/configuration_xarm.py)
robot:                    # XarmConfig fields (--robot.<key>)
  ip: 192.168.1.185
  fps: 10                 # commands per second; 50-step episodes are 5 s
  image_size: 256         # center square crop of the camera frame, resized
  camera_name: front
  step_size: 0.02         # m per unit delta action (keyboard_ee / gamepad emit -1, 0, 1)
  workspace_min: [0.25, -0.3, 0.0]
  workspace_max: [0.65, 0.3, 0.4]
  table_z: 0.0            # the table surface (base mounted on the table)
  min_clearance: 0.005
  max_step: 0.025         # m per command, per axis
  max_speed: 0.25         # m/s, per axis (also the Cartesian speed sent with every command)
  max_acc: 1000.0         # mm/s^2
  home: [0.4, 0.0, 0.25]
  home_rpy: [180.0, 0.0, 0.0]   # tool pointing down, degrees
  home_speed: 50.0        # mm/s: connect moves home slowly
  motion_mode: 7          # Cartesian online planning (firmware >= 1.13); use 0 on older firmware
  gripper_open: 850.0
  gripper_closed: 0.0
  gripper_speed: 3000.0
  pick_height: 0.1        # the pick detector: end-effector this high, gripper closed on the object
  gripper_holding: 0.05
  cameras:
    front: {type: intelrealsense, serial_number_or_name: "000000000000", width: 640, height: 480, fps: 30}
    # or: front: {type: opencv, index_or_path: 0, width: 640, height: 480, fps: 30}
record:
  reset_time_s: 20        # seconds between episodes for the operator to reset the scene
