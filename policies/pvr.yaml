# PVR, frozen (MoCo-v2 ResNet-50, ImageNet; CC BY-NC 4.0): the paper's PVR row. Every frame is embedded once into the
# feature cache; the head trains on the stored features.
description: "Frozen PVR (2048-d conv5 (pvr_fused: true for the 6262-d multi-layer variant)) + Flare fusion + BatchNorm1d + MLP head"
policy:                   # fields of PvrConfig (--policy.<key>)
  type: pvr
  n_obs_steps: 3          # frame stack, fused Flare-style in feature space
  resize_size: 256        # resize 256 -> center crop 224 -> ImageNet mean/std
  crop_size: 224
  pvr_fused: false        # true: layer3 + layer4 compressed + conv5 (6262-d), three files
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
