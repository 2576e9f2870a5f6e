# Pen at the paper's training length: its protocol exactly, at 84 px.
description: "Pen at the paper's length: lfs vs lfs_aug on Adroit pen, 100 DAPG demos, 100 epochs, 84 px"
# The paper's protocol (Sec. 4.1): 100 demos, 100 epochs, evaluated every 2 epochs on 25 episodes,
# the mean of the 3 best, 5 seeds. Why 84 px: 3,900 steps of batch 256 cost about 0.5 s a step at
# 84 px on this 2-core CPU and about 8 s at 256 px (docs/results/speed.md), so ten runs fit about a
# day at 84 px and not at 256; 84 px is DrQ's size and table2_pen's, so the two differ in length (and
# precision: table2_pen's runs are fp32).
# studies/pen_256px.yaml tests resolution at 30 epochs first; if it shows that 256 px is what makes
# the shift pay, this study's image_size should follow it (lerobot study ... image_size=256).
scale: "84 px, 100 demos, 100 epochs (evaluated every 2, 25 episodes, top-3 mean), 5 seeds, bf16"
# Precision: bf16, adopted by measurement (docs/results/precision_cpu.md: on table2_reacher's runs both
# policies' bf16 means lie inside their fp32 95% intervals and the bf16 - fp32 intervals include 0;
# a run takes 9 min instead of 16). On a CPU without bf16 instructions, precision=fp32 is faster.
# Measured (2026-12-25, alone on 2 cores of an AMD EPYC with AVX512-BF16): the first run (lfs seed 1)
# took 31.2 min: 16.5 min of 3,950 training steps, then 50 evaluations of 25 episodes (about 14 min),
# so the 10 runs take about 5.2 h here; collecting the 100 demos took 1.2 min. Its first 8 runs took
# 29.6-34.7 min (median 31.9).
dataset: adroit_pen
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
train:
  epochs: 100
  eval_every_epochs: 2
  eval_episodes: 25
  precision: bf16
policies: [lfs, lfs_aug]
seeds: [1, 2, 3, 4, 5]
