# lfs vs lfs_aug at a CPU-sized scale on reacher-easy, where the paper's gap is large (261 -> 657).
description: "lfs vs lfs_aug on DMC reacher-easy at a CPU-sized scale: 84 px, 20 demos, 3 seeds"
dataset: dmc_reacher_easy
collect:                  # keys of `lerobot collect`
  episodes: 20
  image_size: 84          # pad 4 px for the shift (the paper's 12 px at 256), center crop 74
train:                    # keys of `lerobot train`
  epochs: 12
  eval_every_epochs: 4
  eval_episodes: 5
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
