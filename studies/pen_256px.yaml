# Pen at the paper's resolution, beside table2_pen (84 px): does random shift pay at 256 px?
description: "Pen at 256 px: lfs vs lfs_aug on Adroit pen, 100 DAPG demos, the paper's resolution"
# Why: at 84 px and 30 epochs lfs beat lfs_aug (table2_pen), the reverse of the paper, and one lfs_aug
# run at 100 epochs stayed flat (45%). The paper trains at 256 px (crop 224), where a ConvNet without
# augmentation has nine times the pixels to overfit 100 demos and the shift (12 px) regularizes it;
# pen's in-hand orientation is a few pixels at 84. Everything else is table2_pen's (30 epochs,
# evaluated every 5 on 25 episodes, fast rendering, seeds 1-3; 4-5 below), so the studies differ in resolution
# and precision (table2_pen's runs predate the bf16 measurement).
scale: "256 px, 100 demos, 30 epochs (evaluated every 5, 25 episodes, top-3 mean), 5 seeds, bf16"
# Precision: bf16, adopted by measurement (docs/results/precision_cpu.md: on table2_reacher's runs both
# policies' bf16 means lie inside their fp32 95% intervals and the bf16 - fp32 intervals include 0;
# a run takes 9 min instead of 16). On a CPU without bf16 instructions, precision=fp32 is faster.
# Seeds 2-3 (registered 2026-12-24, before their runs): seed 1 ran in bf16 on a CPU with bf16
# instructions; the machine left for seeds 2-3 has none (bf16 there: about 50 s a step), so they run as
# `lerobot study study=pen_256px precision=fp32 seeds=2,3` (runs/study-pen_256px-fp32; seed 1 in fp32 to
# follow as budget allows). That machine was lost before any fp32 run finished (none was recorded); the
# next one (2026-12-24, AMD EPYC with avx512_bf16) runs them as the preset says, in bf16 like seed 1:
# `lerobot study study=pen_256px seeds=2,3`. Reading: resolution explains the reversal if lfs_aug - lfs
# over seeds 1-3 (seed 1 in bf16, pooled: the precision study found the two equivalent) is above 0 with
# a 95% Welch interval above 0; it is ruled out if that interval lies below 0; otherwise undecided at 3
# seeds, and the 256 px minus 84 px gap of the two policies is reported beside it.
# Seeds 4-5 (registered 2026-12-24, after the 3-seed reading came out undecided at -9.8 [-22.8, 3.2] and
# before any seed-4 or seed-5 run): the paper's 5 seeds, `lerobot study study=pen_256px seeds=4,5`, in
# bf16. The reading above is applied once more to seeds 1-5; a second look at the same question, so an
# interval that only just excludes 0 at 5 seeds is reported as such (no correction for the two looks).
# Result (5 seeds, docs/results/pen_candidates.md): lfs 62.7, 66.7, 57.3, 52.0, 66.7%; lfs_aug 45.3,
# 54.7, 57.3, 49.3, 42.7%; lfs_aug - lfs = -11.2 [-20.3, -2.1]: ruled out (the interval lies below 0).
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
seeds: [1, 2, 3, 4, 5]
