# xArm 7 pick (paper: 20 teleoperated demos, 1 epoch of BC, 20 trials with a success detector,
# a single frame). Recorded with `lerobot record`, not collected by an oracle.
description: "xArm 7 pick: static third-person camera 'front', 256x256 RGB, 50-step episodes at 10 Hz"
env:                      # the twin's LeRobot EnvConfig (lerobot train / eval on data recorded in the twin)
  type: lfs_xarm_sim
  task: pick
  cameras: [front]
  image_size: 256
  episode_length: 50
  robot: xarm7_sim
record:                   # lerobot record defaults (robot=, teleop=, episodes=)
  robot: xarm7_sim
  teleop: scripted
  episodes: 20
policy:                   # overrides of the policy preset's fields for this dataset
  n_obs_steps: 1          # a single frame (the paper's real-robot setting)
train:                    # ProtocolConfig fields (lfs_lerobot/protocol.py)
  epochs: 1               # "1 epoch is sufficient for our real robot experiments"
  eval_every_epochs: 1
eval:
  episodes: 20            # trials
  metric: success
