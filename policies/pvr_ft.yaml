# PVR finetuned with BC, no augmentation (Table 4: finetuned, no data aug).
# Only what differs from the defaults (PvrFtConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=pvr_ft dataset=<preset> explain=true` lists every value and its source.
description: "PVR finetuned + Flare fusion + BatchNorm1d + MLP head, no augmentation"
policy:
  type: pvr_ft
