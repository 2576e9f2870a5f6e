# table2_reacher at five times its epochs (30): does lfs_aug overtake lfs with longer training?
# Everything else is table2_reacher's, so the two differ in training length (and precision: table2_reacher's
# runs are fp32; table2_reacher_bf16 is the same 6 epochs in bf16).
# Why 30 epochs: at 6, lfs_aug's training loss was still falling when its runs ended; the paper trains
# 100. An evaluation every 5 epochs keeps the evaluations' cost near table2's (6 against 6).
description: "Table 2 at CPU scale: lfs vs lfs_aug on DMC reacher-easy, 100 demos, 84 px, 30 epochs"
# Seeds: 5, chosen from the measured cost of the first run (table2_reacher_30ep lfs seed 1: 25.1 min,
# 2026-12-25, alone on 2 cores of an AMD EPYC with AVX512-BF16): 10 runs of each DMC task are about
# 4.2 h, which fits #31's 24 h budget beside pen's and relocate's paper-length runs.
scale: "84 px, 100 demos, 30 epochs (evaluated every 5, 10 episodes, top-3 mean), 5 seeds, bf16"
# Precision: bf16, adopted by measurement (docs/results/precision_cpu.md: on table2_reacher's runs both
# policies' bf16 means lie inside their fp32 95% intervals and the bf16 - fp32 intervals include 0;
# a run takes 9 min instead of 16). On a CPU without bf16 instructions, precision=fp32 is faster.
dataset: dmc_reacher_easy
collect:                  # keys of `lerobot collect`
  episodes: 100
  image_size: 84
  render_quality: fast
train:                    # keys of `lerobot train`
  epochs: 30
  eval_every_epochs: 5
  eval_episodes: 10
  precision: bf16
policies: [lfs, lfs_aug]
seeds: [1, 2, 3, 4, 5]
