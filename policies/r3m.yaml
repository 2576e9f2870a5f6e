# R3M, frozen (ResNet-50, Ego4D; MIT): the paper's R3M row. Every frame is embedded once into the
# feature cache; the head trains on the stored features.
description: "Frozen R3M (2048-d) + Flare fusion + BatchNorm1d + MLP head"
policy:                   # fields of R3mConfig (--policy.<key>)
  type: r3m
  n_obs_steps: 3          # frame stack, fused Flare-style in feature space
  resize_size: 256        # resize 256 -> center crop 224 -> ImageNet mean/std
  crop_size: 224
  feature_cache: true     # $HF_LEROBOT_HOME/lfs/feature_cache/<key>/
  hidden_dim: 256
  num_hidden_layers: 3
  use_state: false        # the paper's policies see images only
  lr: 0.001
train:                    # LeRobot TrainPipelineConfig fields, plus `epochs`
  batch_size: 256
  epochs: 100
  protocol: paper
  eval_every_epochs: 2
  num_workers: 2
