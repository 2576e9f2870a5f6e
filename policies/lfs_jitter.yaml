# LfS with random shift + strong color jitter (the paper's robustness experiments).
description: "LfS ConvNet + Flare fusion + MLP head, random shift + color jitter (per sample, shared by its stack)"
policy:                   # fields of LfsJitterConfig (--policy.<key>)
  type: lfs_jitter
  n_obs_steps: 3          # frame stack, fused Flare-style in feature space
  crop_fraction: 0.875    # 256 -> 224 center crop
  shift_pad_fraction: 0.046875   # 12 px at 256 (4 px at 84)
  jitter_brightness: 0.4  # factor ~ U[0.6, 1.4]
  jitter_contrast: 0.4
  jitter_saturation: 0.4
  jitter_hue: 0.5         # hue shift ~ U[-0.5, 0.5] of a turn
  num_conv_layers: 5
  num_filters: 32
  hidden_dim: 256
  num_hidden_layers: 3
  use_state: false        # the paper's policies see images only
  lr: 0.001
train:                    # LeRobot TrainPipelineConfig fields, plus `epochs`
  batch_size: 256
  epochs: 100             # converted to LeRobot steps from the dataset size and batch size
  protocol: paper         # evaluate every 2 epochs with lerobot-eval, report the mean of the 3 best
  eval_every_epochs: 2
  num_workers: 2
