# The paper's Table 2, Adroit pen row, at a CPU scale.
description: "Table 2 at CPU scale: lfs vs lfs_aug on Adroit pen, 100 DAPG demos, 84 px"
# Why this scale: the paper's 100 demos (successes of the DAPG expert, 100 steps each) are 10k
# frames, a fifth of a DMC row's, so 30 epochs cost what 6 DMC epochs do; evaluated every 5 epochs
# on 25 episodes (success rate), 84 px with "fast" rendering (Adroit's shadow maps dominate the
# software renderer's cost).
scale: "84 px, 100 demos, 30 epochs (evaluated every 5, 25 episodes, top-3 mean), 3 seeds"
dataset: adroit_pen
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
train:
  epochs: 30
  eval_every_epochs: 5
  eval_episodes: 25
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
