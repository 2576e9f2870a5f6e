# The paper's Table 2, Adroit relocate row, at the paper's scale: for a GPU (a CPU needs days; the times:
# docs/studies_at_paper_scale.md). Smaller on the command line, without editing this file:
#   lerobot study study=table2_paper_adroit_relocate seeds=1,2 epochs=20 device=cuda
# The paper's protocol (Sec. 4.1): 256 px frames (center crop 224, shift pad 12), 100 demos, batch 256,
# 100 epochs evaluated every 2 on 25 episodes, the mean of the 3 best evaluations, 5 seeds; full
# rendering (no render_quality: fast). The policy reads the first camera, 'fixed' (the paper averages
# two camera views).
description: "Table 2 at paper scale: lfs vs lfs_aug on Adroit relocate, 100 DAPG demos, 256 px"
scale: "256 px, 100 demos, 100 epochs (evaluated every 2, 25 episodes, top-3 mean), 5 seeds"
dataset: adroit_relocate
collect:                  # keys of `lerobot collect`
  episodes: 100
  image_size: 256
train:                    # keys of `lerobot train`
  epochs: 100
  eval_every_epochs: 2
  eval_episodes: 25
policies: [lfs, lfs_aug]
seeds: [1, 2, 3, 4, 5]
