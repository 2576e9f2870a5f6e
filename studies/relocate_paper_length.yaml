# Relocate at the paper's training length: its protocol exactly, at 84 px (studies/pen_paper_length.yaml's
# twin for the second Adroit task).
description: "Relocate at the paper's length: lfs vs lfs_aug on Adroit relocate, 100 DAPG demos, 100 epochs, 84 px"
# The paper's protocol (Sec. 4.1): 100 demos, 100 epochs, evaluated every 2 epochs on 25 episodes,
# the mean of the 3 best, 5 seeds. Why 84 px: pen_paper_length's reason (a 256 px step costs about
# 16 times an 84 px one on this 2-core CPU, docs/results/speed.md), and table2_relocate's size, so the
# two differ only in length.
# Cost, estimated before any run from table2_relocate's measured runs (11.9-15.6 min for 30 epochs
# evaluated 6 times) and pen_paper_length's (50 evaluations of 25 pen episodes take about 14 min;
# relocate's episodes are twice as long): about 27 min of training and 28 of evaluation, so about
# 55 min a run and 9 h for the 10 runs.
# Seeds: 3, not the paper's 5: #31's 24 h budget holds 6 such runs beside the other studies (add seeds 4-5
# later with `lerobot study study=relocate_paper_length seeds=1,2,3,4,5`).
scale: "84 px, 100 demos, 100 epochs (evaluated every 2, 25 episodes, top-3 mean), 3 seeds, bf16"
# Precision: bf16, adopted by measurement (docs/results/precision_cpu.md). On a CPU without bf16
# instructions, precision=fp32 is faster.
dataset: adroit_relocate
collect:
  episodes: 100
  image_size: 84
  render_quality: fast
train:
  epochs: 100
  eval_every_epochs: 2
  eval_episodes: 25
  precision: bf16
policies: [lfs, lfs_aug]
seeds: [1, 2, 3]
