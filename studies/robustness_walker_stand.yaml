# The paper's visual robustness study (Table 3 / Figure 5) on DMC walker-stand, at the CPU scale of
# studies/table2_walker_stand.yaml (lerobot report studies=robustness_walker_stand,robustness_finger_spin).
description: "Robustness at CPU scale: lfs, lfs_aug, lfs_jitter, lfs_overlay on DMC walker-stand, clean and in DMC-GB's test domains"
# Why this scale: Table 2's (one run near a quarter of an hour on 2 cores), so a run here costs one Table 2
# run plus the test-domain evaluations of its 3 selected checkpoints (2 domains x 3 x 10 episodes).
# Why these tasks: walker-stand and finger-spin support video backgrounds (reacher-easy is omitted, as
# in the paper) and have the cheapest of the suite's SAC oracles (docs/oracles.md).
scale: "84 px, 100 demos, 6 epochs (evaluated every epoch, 10 episodes, top-3 mean; the same 3 checkpoints in each test domain), 3 seeds"
dataset: dmc_walker_stand
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
train:
  epochs: 6
  eval_every_epochs: 1
  eval_episodes: 10
policies: [lfs, lfs_aug, lfs_jitter, lfs_overlay]
seeds: [1, 2, 3]
eval_domains: [none, color_hard, video]   # lfs_lerobot/envs/distraction.py; background_dir: <folder> for your own clips
# Its lfs and lfs_aug runs are table2_walker_stand's (the same data and training keys, checked): `lerobot
# study` copies their records (and evaluates them in the test domains on their checkpoints, when runs/ has
# them) instead of training them.
reuse_runs_from: table2_walker_stand
