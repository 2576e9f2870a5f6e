# The paper's Table 2, real-robot pick row, on the xArm's MuJoCo twin at a CPU scale.
description: "Table 2 at CPU scale: lfs vs lfs_aug on the xArm twin's pick, 20 scripted demos, 256 px"
# Why this scale: the paper's 20 demos, single frame (the dataset preset's n_obs_steps: 1) and 256 px,
# on table2_xarm_reach's schedule (100 epochs of batch 64, evaluated every 10 on 20 trials), chosen by
# the learning curve of lfs_aug seed 1 (docs/results/runs/curves-xarm_pick/, measured 2026-12-24 before
# any lfs run): 40% at epoch 10, then 15-95% from epoch 20 on (60, 55, 70, 15, 65, 35, 40, 95, 45; 20
# trials are few, and the swings have no trend), training loss 0.037 at epoch 20 and 0.014 at 100,
# top-3 mean 76.7%. 1000 frames make 100 epochs 1560 steps: 28.5 min a run on one core beside another
# job, so 3 seeds of both policies take about 3 h here in fp32.
# Precision: bf16 (set 2026-12-25, before any run of this study), the precision adopted for CPU studies
# by measurement (docs/results/precision_cpu.md; at 256 px a bf16 step is 2.4x faster than fp32's,
# docs/results/speed.md). The learning curve above ran in fp32; on a CPU without bf16 instructions,
# precision=fp32 is faster.
# Measured (2026-12-25, alone on 2 cores of an AMD EPYC with AVX512-BF16): 7.3-8.5 min a run, 0.8 h
# for the 6 runs; recording the 20 demos took 2 min.
scale: "256 px, 20 demos, 100 epochs of batch 64 (evaluated every 10, 20 trials, top-3 mean), 3 seeds, bf16"
dataset: xarm_pick
record:                   # keys of `lerobot record` (the twin, its scripted demonstrator)
  robot: xarm7_sim
  teleop: scripted
  episodes: 20
train:
  epochs: 100
  eval_every_epochs: 10
  eval_episodes: 20
  batch_size: 64
  precision: bf16
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
