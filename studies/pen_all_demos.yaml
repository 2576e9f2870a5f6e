# Pen with every expert episode kept, beside table2_pen (the expert's successes only): does random
# shift pay when the demonstrations include the expert's failures?
description: "Pen, all demos: lfs vs lfs_aug on Adroit pen, 100 DAPG episodes successes and failures alike, 84 px"
# Why: table2_pen keeps only the DAPG expert's successful episodes (`keep_only_successful`, about 64%
# of its seeds), on the belief that the paper's demonstrations are successes. PVR's generation script
# is not public (../shared/reference/paper-protocol-and-envs.md, section 3), so its 100 demos may be
# the expert's first 100 rollouts, failures included. Near-miss episodes are harder to imitate, so lfs
# without augmentation may overfit them more; the issue lists this as a candidate difference. Everything
# else is table2_pen's (84 px, fast rendering, near view, 30 epochs evaluated every 5 on 25 episodes,
# fp32), one seed first: the issue's "one small, pre-registered run".
# Its dataset differs only in keep_only_successful, which the dataset folder's name does not carry, so
# it needs its own folder:
#   lerobot study study=pen_all_demos root=$HF_LEROBOT_HOME/lfs/adroit_pen-image_size84-fast-all_demos
# Pre-registered reading (2026-12-24, before the runs), the far view's rule: the near view's seed 1 on
# successes only gives lfs_aug - lfs = -13.4 points; one seed's difference of two top-3 means at 25
# episodes has a standard deviation of about 6.7 points. Keeping failures is named a cause if its
# lfs_aug - lfs is above +13.4 (two SDs above 0), and then seeds 2-3 follow; below -13.4 it is ruled
# out; in between it is undecided at one seed.
# Seed 1 (2026-12-24): lfs 46.7%, lfs_aug 42.7%, -4.0: undecided (successes only, the same seed: 54.7%,
# 41.3%, -13.4). Second reading, registered after seed 1 and before seeds 2-3 (`seeds=1,2,3` on the
# command line), the far view's: keeping failures explains the reversal if lfs_aug - lfs over 3 seeds is
# above 0 with a 95% Welch interval above 0; it is ruled out if that interval lies below 0; otherwise
# undecided at 3 seeds, with each policy's change from table2_pen (all minus successes only) beside it.
# Result (3 seeds, docs/results/pen_candidates.md): lfs 46.7, 53.3, 42.7%; lfs_aug 42.7, 46.7, 49.3%;
# lfs_aug - lfs = -1.3 [-12.3, 9.7]: undecided at 3 seeds. Against table2_pen: lfs -4.0 [-15.0, 7.0],
# lfs_aug +3.6 [-3.7, 10.8], both intervals across 0.
scale: "84 px, 100 demos (successes and failures), 30 epochs (evaluated every 5, 25 episodes, top-3 mean), 3 seeds"
dataset: adroit_pen
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
  keep_only_successful: false
train:
  epochs: 30
  eval_every_epochs: 5
  eval_episodes: 25
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
