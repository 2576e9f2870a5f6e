# LfS with random shift + random overlay (SODA/SVEA: blend with an out-of-domain image).
description: "LfS ConvNet + Flare fusion + MLP head, random shift + random overlay (alpha 0.5)"
policy:                   # fields of LfsOverlayConfig (--policy.<key>)
  type: lfs_overlay
  n_obs_steps: 3          # frame stack, fused Flare-style in feature space
  crop_fraction: 0.875    # 256 -> 224 center crop
  shift_pad_fraction: 0.046875   # 12 px at 256 (4 px at 84)
  overlay_alpha: 0.5      # frame * 0.5 + image * 0.5, as in SODA/SVEA
  # overlay_dir: /data/places365   # a folder of images; unset = scikit-image's bundled samples
  overlay_max_images: 1000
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
