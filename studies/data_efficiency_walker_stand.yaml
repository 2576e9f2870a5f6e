# The paper's data-efficiency study (Figure 7: 10 / 25 / 100 demonstrations) on DMC walker-stand, at the CPU
# scale of studies/table2_walker_stand.yaml
# (lerobot report studies=data_efficiency_walker_stand,data_efficiency_finger_spin).
description: "Data efficiency at CPU scale: lfs vs lfs_aug on DMC walker-stand with 10, 25 and 100 demos"
# Why this scale: Table 2's at 100 demos; with fewer demos the epochs and the evaluation interval grow
# by 100 / N, so every run takes the same optimizer steps and evaluation points (lerobot study's doc).
scale: "84 px, 10 / 25 / 100 demos, the optimizer steps of 6 epochs of 100 demos (6 evaluations, 10 episodes, top-3 mean), 3 seeds"
dataset: dmc_walker_stand
collect:
  image_size: 84
  render_quality: fast
train:
  epochs: 6
  eval_every_epochs: 1
  eval_episodes: 10
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
demos: [10, 25, 100]
# Its 100-demo runs are table2_walker_stand's (the same data and training keys, checked): `lerobot study`
# copies their records from runs/study-table2_walker_stand or docs/results/runs/ instead of training them.
reuse_runs_from: table2_walker_stand
