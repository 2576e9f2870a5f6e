# The paper's Table 2, reacher row, at a CPU scale (lerobot report studies=table2_reacher,...).
description: "Table 2 at CPU scale: lfs vs lfs_aug on DMC reacher-easy, 100 demos, 84 px"
# Why this scale: the paper's 100 demos of 500 steps and its shift-to-image ratio (12/256 -> 4 px at
# 84 px); 84 px (DrQ's size) is 9x fewer pixels than 256, and 6 epochs of batch 256 (1170 steps)
# with an evaluation every epoch keep one run near a quarter of an hour on 2 cores, so the four
# Table 2 studies fit about 6 hours; "fast" rendering (no shadows/reflections) for the same reason.
scale: "84 px, 100 demos, 6 epochs (evaluated every epoch, 10 episodes, top-3 mean), 3 seeds"
dataset: dmc_reacher_easy
collect:                  # keys of `lerobot collect`
  episodes: 100
  image_size: 84
  render_quality: fast
train:                    # keys of `lerobot train`
  epochs: 6
  eval_every_epochs: 1
  eval_episodes: 10
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
