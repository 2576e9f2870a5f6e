# LfS: the paper's shallow ConvNet trained from scratch, with random-shift augmentation.
# Only what differs from the defaults (LfsAugConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=lfs_aug dataset=<preset> explain=true` lists every value and its source.
description: "LfS ConvNet + Flare fusion + MLP head, random shift (pad 12 at 256 px)"
policy:
  type: lfs_aug
