# Any pre-trained encoder (encoder=, required), finetuned with BC, no augmentation (as Table 4's rows).
# Only what differs from the defaults (FrozenFtConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=frozen_ft encoder=... dataset=<preset> explain=true` lists every value and its source.
description: "Encoder named by encoder=, finetuned + Flare fusion + BatchNorm1d + MLP head, no augmentation"
policy:
  type: frozen_ft
