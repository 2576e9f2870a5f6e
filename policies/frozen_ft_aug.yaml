# Any pre-trained encoder (encoder=, required), finetuned with BC and random shift (as Table 4's rows).
# Only what differs from the defaults (FrozenFtAugConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=frozen_ft_aug encoder=... dataset=<preset> explain=true` lists every value and its
# source.
description: "Encoder named by encoder=, finetuned + Flare fusion + BatchNorm1d + MLP head, random shift (pad 12 at 256 px)"
policy:
  type: frozen_ft_aug
