# R3M finetuned with BC and random shift (Table 4: finetuned + data aug).
# Only what differs from the defaults (R3mFtAugConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=r3m_ft_aug dataset=<preset> explain=true` lists every value and its source.
description: "R3M finetuned + Flare fusion + BatchNorm1d + MLP head, random shift (pad 12 at 256 px)"
policy:
  type: r3m_ft_aug
