# MVP finetuned with BC, no augmentation (Table 4: finetuned, no data aug).
description: "MVP finetuned + Flare fusion + BatchNorm1d + MLP head, no augmentation"
policy:                   # fields of MvpFtConfig (--policy.<key>)
  type: mvp_ft
  n_obs_steps: 3          # frame stack, fused Flare-style in feature space
  resize_size: 256        # resize 256 -> center crop 224 -> ImageNet mean/std
  crop_size: 224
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
