# Pen with 10 demonstrations, beside table2_pen (100): does random shift pay on pen when lfs has room
# to overfit?
description: "Pen, 10 demos: lfs vs lfs_aug on Adroit pen, 10 DAPG successes, 84 px, table2_pen's optimizer steps"
# Why (registered 2026-12-25, before any run of this preset): four candidates have not turned pen's
# lfs_aug - lfs positive (256 px, the far view, all demos; docs/results/pen_candidates.md). One fact
# stands out: our lfs already reaches its expert on the same seeds (62.2% at 256 px against the DAPG
# expert's 64.0%; 51.6% at 84 px), while the paper's lfs scores 22.0% and its lfs_aug 74.8%. Random
# shift is a regularizer: it can pay only where lfs overfits, and an lfs at its expert's level leaves it
# no room. On DMControl our data-efficiency studies saw lfs_aug ahead at 10 demos and behind at 100
# (docs/results/data_efficiency_cpu.md). This preset shows whether the same holds on pen: 10 of the
# expert's successes (the first 10 seeds that succeed: a set of its own, collected as
# `<root>-10demos`), table2_pen's optimizer steps (300 epochs of 10 demos = 1172 steps against 1176 for
# 30 epochs of 100), evaluated 6 times on 25 episodes as table2_pen is. bf16 (adopted by measurement,
# docs/results/precision_cpu.md) where table2_pen is fp32.
# Pre-registered reading: seed 1 first, the far view's rule (studies/pen_far_view.yaml): one seed's
# difference of two top-3 means at 25 episodes has a standard deviation of about 6.7 points (measured
# at 100 demos; more at 10, so the rule is if anything lenient). Overfitting room is named the cause of
# the reversal if lfs_aug - lfs at 10 demos is above +13.4 points, ruled out if below -13.4, undecided
# in between. Seeds 2-3 follow, whatever seed 1 shows, if seed 1's two runs took under 25 min together
# on this session's machine; then the reading is the 3-seed one: named if lfs_aug - lfs has a 95%
# Welch interval above 0, ruled out if below 0, undecided otherwise, with each policy's change from
# table2_pen (10 minus 100 demos) beside it.
# Result (docs/results/pen_candidates.md): seed 1 lfs 37.3%, lfs_aug 40.0%, +2.7: undecided at one seed;
# its runs took 6.8 + 6.9 min, so seeds 2-3 followed. 3 seeds: lfs 37.3, 26.7, 29.3%; lfs_aug 40.0,
# 40.0, 30.7%; lfs_aug - lfs = +5.8 [-6.6, 18.2]: undecided at 3 seeds. 10 minus 100 demos: lfs -20.4
# [-31.8, -9.1], lfs_aug -5.8 [-18.2, 6.7].
scale: "84 px, 10 demos, the optimizer steps of 30 epochs of 100 demos (6 evaluations, 25 episodes, top-3 mean), 3 seeds, bf16"
dataset: adroit_pen
collect:
  image_size: 84
  render_quality: fast
train:
  epochs: 300
  eval_every_epochs: 50
  eval_episodes: 25
  precision: bf16
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
demos: [10]
