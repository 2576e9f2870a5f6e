# The xArm 7's MuJoCo twin: the real preset's features, control rate and safety limits, plus the
# scene randomization and the paper's success detectors. No hardware; runs headless (MUJOCO_GL=egl).
description: "MuJoCo twin of the xArm 7 setup: same features and safety layer, reach and pick scenes, 50-step episodes"
type: xarm_sim
robot:                    # XarmSimConfig fields (--robot.<key>)
  fps: 10
  image_size: 256
  camera_name: front
  step_size: 0.02
  workspace_min: [0.25, -0.3, 0.0]
  workspace_max: [0.65, 0.3, 0.4]
  table_z: 0.0
  min_clearance: 0.005
  max_step: 0.025
  max_speed: 0.25
  home: [0.4, 0.0, 0.25]
  episode_length: 50      # the paper's episode length
  seed: 0                 # scene of episode i: seed + i (lerobot record continues the count on resume)
  reach_goal_min: [0.3, -0.2, 0.025]  # blue target (2.5 cm ball) resting on the table, uniform in
  reach_goal_max: [0.55, 0.2, 0.025]  # this area, as a real target sits on the table
  pick_object_min: [0.35, -0.15, 0.0] # red octagonal prism on the table (xy; z ignored)
  pick_object_max: [0.55, 0.15, 0.0]
  reach_threshold: 0.05   # success: end-effector within 5 cm of the target at the end
  pick_height: 0.1        # success: object bottom 10 cm above the table at the end
record:
  reset_time_s: 0         # the twin resets itself
