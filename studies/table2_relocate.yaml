# The paper's Table 2, Adroit relocate row, at a CPU scale.
description: "Table 2 at CPU scale: lfs vs lfs_aug on Adroit relocate, 100 DAPG demos, 84 px"
# Why this scale: table2_pen's (84 px, fast rendering, 30 epochs evaluated every 5 on 25 episodes), so
# the two Adroit rows are read alike; relocate's episodes are 200 steps, twice pen's, so a run costs
# about twice a pen run (about 45 min on 2 cores, estimated from pen's step time: the same model and
# image size) in fp32.
# Precision: bf16 (set 2026-12-25, before any run of this study), the precision adopted for CPU studies
# by measurement (docs/results/precision_cpu.md; table2_pen's runs predate it). A pen run of 1176
# steps at 84 px in bf16 takes 6-7.5 min on this project's AMD EPYC (pen_10_demos); relocate's 30 epochs
# are twice the steps and its episodes twice as long, so a run should take about 15 min there. On a CPU
# without bf16 instructions, precision=fp32 is faster. Measured there (2026-12-25, alone on 2 cores
# but for short test runs beside lfs_aug seed 2): 11.9-15.6 min a run, median 13, 1.3 h for the 6 runs.
scale: "84 px, 100 demos, 30 epochs (evaluated every 5, 25 episodes, top-3 mean), 3 seeds, bf16"
dataset: adroit_relocate
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
train:
  epochs: 30
  eval_every_epochs: 5
  eval_episodes: 25
  precision: bf16
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
