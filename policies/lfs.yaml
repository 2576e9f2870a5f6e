# LfS without augmentation (the paper's "LfS" row).
# Only what differs from the defaults (LfsConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=lfs dataset=<preset> explain=true` lists every value and its source.
description: "LfS ConvNet + Flare fusion + MLP head, no augmentation"
policy:
  type: lfs
