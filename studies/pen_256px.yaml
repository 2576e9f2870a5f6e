# Pen at the paper's resolution, beside table2_pen (84 px): does random shift pay at 256 px?
description: "Pen at 256 px: lfs vs lfs_aug on Adroit pen, 100 DAPG demos, the paper's resolution"
# Why: at 84 px and 30 epochs lfs beat lfs_aug (table2_pen), the reverse of the paper, and one lfs_aug
# run at 100 epochs stayed flat (45%). The paper trains at 256 px (crop 224), where a ConvNet without
# augmentation has nine times the pixels to overfit 100 demos and the shift (12 px) regularizes it;
# pen's in-hand orientation is a few pixels at 84. Everything else is table2_pen's (30 epochs,
# evaluated every 5 on 25 episodes, fast rendering, 3 seeds), so the two studies differ in resolution
# and precision (table2_pen's runs predate the bf16 measurement).
scale: "256 px, 100 demos, 30 epochs (evaluated every 5, 25 episodes, top-3 mean), 3 seeds, bf16"
# Precision: bf16, adopted by measurement (docs/results/precision_cpu.md: on table2_reacher's runs both
# policies' bf16 means lie inside their fp32 95% intervals and the bf16 - fp32 intervals include 0;
# a run takes 9 min instead of 16). On a CPU without bf16 instructions, precision=fp32 is faster.
dataset: adroit_pen
collect:
  episodes: 100
  image_size: 256
  render_quality: fast
train:
  epochs: 30
  eval_every_epochs: 5
  eval_episodes: 25
  precision: bf16
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
