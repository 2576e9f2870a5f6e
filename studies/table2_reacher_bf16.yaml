# table2_reacher in bf16 mixed precision: the measurement that decides the CPU studies' precision.
description: "table2_reacher at bf16: lfs vs lfs_aug on DMC reacher-easy, 100 demos, 84 px, bf16 autocast"
# Why: bf16 (LeRobot's use_amp; AMX on this CPU) makes a step 1.5-2.4x faster (docs/results/speed.md)
# but changes the numerics. Everything but the precision is table2_reacher's, so its committed fp32
# records are the comparison: bf16 is adopted if, for both policies, its mean lies inside the fp32
# 95% interval and the Welch interval of (bf16 - fp32) includes 0. The ConvNet is compiled
# (lerobot train's default at >= 1000 steps), as in the fp32 runs.
scale: "84 px, 100 demos, 6 epochs (evaluated every epoch, 10 episodes, top-3 mean), 3 seeds, bf16"
dataset: dmc_reacher_easy
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
train:
  epochs: 6
  eval_every_epochs: 1
  eval_episodes: 10
  precision: bf16
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
