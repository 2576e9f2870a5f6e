# MVP finetuned with BC, no augmentation (Table 4: finetuned, no data aug).
# Only what differs from the defaults (MvpFtConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=mvp_ft dataset=<preset> explain=true` lists every value and its source.
description: "MVP finetuned + Flare fusion + BatchNorm1d + MLP head, no augmentation"
policy:
  type: mvp_ft
