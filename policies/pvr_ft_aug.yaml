# PVR finetuned with BC and random shift (Table 4: finetuned + data aug).
# Only what differs from the defaults (PvrFtAugConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=pvr_ft_aug dataset=<preset> explain=true` lists every value and its source.
description: "PVR finetuned + Flare fusion + BatchNorm1d + MLP head, random shift (pad 12 at 256 px)"
policy:
  type: pvr_ft_aug
