# R3M finetuned with BC, no augmentation (Table 4: finetuned, no data aug).
# Only what differs from the defaults (R3mFtConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=r3m_ft dataset=<preset> explain=true` lists every value and its source.
description: "R3M finetuned + Flare fusion + BatchNorm1d + MLP head, no augmentation"
policy:
  type: r3m_ft
