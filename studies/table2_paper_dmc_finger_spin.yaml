# The paper's Table 2, DMC finger-spin row, at the paper's scale: for a GPU (a CPU needs days; the times:
# docs/studies_at_paper_scale.md). Smaller on the command line, without editing this file:
#   lerobot study study=table2_paper_dmc_finger_spin seeds=1,2 epochs=20 device=cuda
# The paper's protocol (Sec. 4.1): 256 px frames (center crop 224, shift pad 12), 100 demos, batch 256,
# 100 epochs evaluated every 2 on 10 episodes, the mean of the 3 best evaluations, 5 seeds; full
# rendering (no render_quality: fast).
description: "Table 2 at paper scale: lfs vs lfs_aug on DMC finger-spin, 100 oracle demos, 256 px"
scale: "256 px, 100 demos, 100 epochs (evaluated every 2, 10 episodes, top-3 mean), 5 seeds"
dataset: dmc_finger_spin
collect:                  # keys of `lerobot collect`
  episodes: 100
  image_size: 256
train:                    # keys of `lerobot train`
  epochs: 100
  eval_every_epochs: 2
  eval_episodes: 10
policies: [lfs, lfs_aug]
seeds: [1, 2, 3, 4, 5]
