# MVP finetuned with BC and random shift (Table 4: finetuned + data aug).
description: "MVP finetuned + Flare fusion + BatchNorm1d + MLP head, random shift (pad 12 at 256 px)"
policy:                   # fields of MvpFtAugConfig (--policy.<key>)
  type: mvp_ft_aug
  n_obs_steps: 3          # frame stack, fused Flare-style in feature space
  resize_size: 256        # resize 256 -> center crop 224 -> ImageNet mean/std
  crop_size: 224
  shift_pad_fraction: 0.046875   # 12 px at 256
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
