# The paper's Table 2, Adroit relocate row, at a CPU scale.
description: "Table 2 at CPU scale: lfs vs lfs_aug on Adroit relocate, 100 DAPG demos, 84 px"
# Why this scale: table2_pen's (84 px, fast rendering, 30 epochs evaluated every 5 on 25 episodes), so
# the two Adroit rows are read alike; relocate's episodes are 200 steps, twice pen's, so a run costs
# about twice a pen run (about 45 min on 2 cores, estimated from pen's step time: the same model and
# image size).
scale: "84 px, 100 demos, 30 epochs (evaluated every 5, 25 episodes, top-3 mean), 3 seeds"
dataset: adroit_relocate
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
