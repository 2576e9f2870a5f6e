# The paper's Table 2, real-robot reach row, on the xArm's MuJoCo twin at a CPU scale.
description: "Table 2 at CPU scale: lfs vs lfs_aug on the xArm twin's reach, 10 scripted demos, 84 px"
# Why this scale: the paper's 10 demos and single frame (the dataset preset's n_obs_steps: 1); its one
# epoch is a handful of steps at this size, so 30 epochs of batch 64 (about 240 steps), evaluated
# every 5 epochs on 20 trials (success rate).
scale: "84 px, 10 demos, 30 epochs of batch 64 (evaluated every 5, 20 trials, top-3 mean), 3 seeds"
dataset: xarm_reach
record:                   # keys of `lerobot record` (the twin, its scripted demonstrator)
  robot: xarm7_sim
  teleop: scripted
  episodes: 10
  image_size: 84
train:
  epochs: 30
  eval_every_epochs: 5
  eval_episodes: 20
  batch_size: 64
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
