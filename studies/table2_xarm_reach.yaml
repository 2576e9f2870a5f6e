# The paper's Table 2, real-robot reach row, on the xArm's MuJoCo twin at a CPU scale.
description: "Table 2 at CPU scale: lfs vs lfs_aug on the xArm twin's reach, 10 scripted demos, 256 px"
# Why this scale: the paper's 10 demos, single frame (the dataset preset's n_obs_steps: 1) and 256 px.
# Learning curves of lfs_aug seed 1 (20 trials per evaluation, top-3 mean; records in
# docs/results/runs/curves-xarm_reach/): at 84 px the 5 cm success radius is about 4 pixels and the
# policy stops short of the target (46.7% over 100 epochs with the target on the table; 13.3% over 400
# epochs with the target floating in a 25 cm tall box, 26.7% at 256 px), so 256 px, where the same
# 100 epochs reach 78.3% (25-85% from epoch 20 on: 20 trials are few). 500 frames: one epoch of
# batch 64 is 8 steps, so 100 epochs (780 steps) evaluated every 10 keep a run near 10 minutes here.
scale: "256 px, 10 demos, 100 epochs of batch 64 (evaluated every 10, 20 trials, top-3 mean), 3 seeds"
dataset: xarm_reach
record:                   # keys of `lerobot record` (the twin, its scripted demonstrator)
  robot: xarm7_sim
  teleop: scripted
  episodes: 10
train:
  epochs: 100
  eval_every_epochs: 10
  eval_episodes: 20
  batch_size: 64
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
