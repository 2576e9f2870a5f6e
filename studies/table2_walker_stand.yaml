# The paper's Table 2, walker-stand row, at a CPU scale.
description: "Table 2 at CPU scale: lfs vs lfs_aug on DMC walker-stand, 100 demos, 84 px"
# Why this scale: as table2_reacher (same frame count: 100 demos of 500 steps), so the two DMC rows
# share one compute budget per run.
scale: "84 px, 100 demos, 6 epochs (evaluated every epoch, 10 episodes, top-3 mean), 3 seeds"
dataset: dmc_walker_stand
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
train:
  epochs: 6
  eval_every_epochs: 1
  eval_episodes: 10
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
