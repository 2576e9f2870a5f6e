# The paper's Table 2, cheetah-run row, at a CPU scale.
description: "Table 2 at CPU scale: lfs vs lfs_aug on DMC cheetah-run, 100 demos, 84 px"
# Why this scale: table2_reacher's and table2_walker_stand's (100 demos of 500 steps, 6 epochs), so the
# DMC rows share one compute budget per run (about a quarter of an hour on 2 cores). Its SAC expert is
# trained on first use if the package ships no actor for it (docs/oracles.md).
scale: "84 px, 100 demos, 6 epochs (evaluated every epoch, 10 episodes, top-3 mean), 3 seeds"
dataset: dmc_cheetah_run
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
train:
  epochs: 6
  eval_every_epochs: 1
  eval_episodes: 10
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
