# LfS without augmentation (the paper's "LfS" row).
description: "LfS ConvNet + Flare fusion + MLP head, no augmentation"
policy:
  type: lfs
  n_obs_steps: 3
  crop_fraction: 0.875
  num_conv_layers: 5
  num_filters: 32
  hidden_dim: 256
  num_hidden_layers: 3
  use_state: false
  lr: 0.001
train:
  batch_size: 256
  epochs: 100
  protocol: paper
  eval_every_epochs: 2
  num_workers: 2
