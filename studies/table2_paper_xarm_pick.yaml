# The paper's Table 2, the xArm twin's pick row, at the paper's scale (on this CPU a few hours; the times:
# docs/studies_at_paper_scale.md). Smaller on the command line, without editing this file:
#   lerobot study study=table2_paper_xarm_pick seeds=1,2 epochs=20 device=cuda
# The paper's real-robot row (20 teleoperated demos, single frame, 256 px, 20 trials), in the MuJoCo
# twin with its scripted demonstrator, on the simulation rows' schedule: the paper's real robot trains
# 1 epoch and 2 seeds, but in the twin 1 epoch is a handful of steps (docs/results/runs/curves-xarm_reach/:
# 100 epochs of batch 64 reach 78% at 256 px), so 100 epochs, every 2, 5 seeds, and batch 64
# (table2_xarm_reach's: 1000 frames are 4 steps an epoch at the paper's 256).
description: "Table 2 at paper scale: lfs vs lfs_aug on the xArm twin's pick, 20 scripted demos, 256 px"
scale: "256 px, 20 demos, 100 epochs of batch 64 (evaluated every 2, 20 trials, top-3 mean), 5 seeds"
dataset: xarm_pick
record:                   # keys of `lerobot record` (the twin, its scripted demonstrator)
  robot: xarm7_sim
  teleop: scripted
  episodes: 20
  image_size: 256
train:                    # keys of `lerobot train`
  epochs: 100
  eval_every_epochs: 2
  eval_episodes: 20
  batch_size: 64
policies: [lfs, lfs_aug]
seeds: [1, 2, 3, 4, 5]
