# Pen's far camera, beside table2_pen (the near, `fixed` camera): does random shift pay there?
description: "Pen, far view: lfs vs lfs_aug on Adroit pen's vil_camera, 100 DAPG demos, 84 px"
# Why: table2_pen and pen_256px train on the near view, where our lfs reaches the DAPG expert's level
# (51.6-62.7% against its 64%) and beats lfs_aug, while the paper's Adroit figures average the near
# and the far view (its appendix shows each). In the far view the hand and the pen are smaller, so
# overfitting 100 demos without augmentation may cost lfs more there. Everything else is table2_pen's
# (84 px, fast rendering, 30 epochs evaluated every 5 on 25 episodes, fp32), one seed: the issue's
# "one small, pre-registered run" per candidate.
# Pre-registered reading (written before the runs): the near view's seed 1 gives lfs_aug - lfs =
# -13.4 points; one seed's difference of two top-3 means at 25 episodes has a standard deviation of
# about 6.7 points (binomial noise of 6 evaluations, measured on table2_pen's records). The view is
# named a cause if the far view's lfs_aug - lfs is above +13.4 (two SDs above 0), and then seeds 2-3
# follow; below -13.4 it is ruled out; in between it is undecided at one seed.
# Seed 1 (commits 1b94870, 7bcd446): lfs 29.3%, lfs_aug 20.0%, -9.3: undecided. Those runs were made
# under MuJoCo 4.2.0 on a dataset collected under it, before the physics was pinned (docs/protocol.md,
# "Reproducing a record"), so they are not comparable with table2_pen's near view seed by seed.
# Second reading, registered after seed 1 and before these runs: all three seeds again under the pinned
# physics, on the dataset table2_pen's cache holds. The view explains the reversal if the far view's
# lfs_aug - lfs is above 0 with a 95% Welch interval above 0; it is ruled out as the explanation if
# that interval lies below 0 (lfs wins in both views); otherwise undecided at 3 seeds, and the far
# minus near difference of the two gaps is reported beside it.
# Result (3 seeds, pinned physics): lfs 40.0%, lfs_aug 22.7%, lfs_aug - lfs = -17.3 [-24.0, -10.7]: ruled out.
scale: "84 px, far view (vil_camera), 100 demos, 30 epochs (evaluated every 5, 25 episodes, top-3 mean), 3 seeds"
dataset: adroit_pen
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
train:
  camera: vil_camera
  epochs: 30
  eval_every_epochs: 5
  eval_episodes: 25
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
