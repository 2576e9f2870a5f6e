# MVP finetuned with BC and random shift (Table 4: finetuned + data aug).
# Only what differs from the defaults (MvpFtAugConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=mvp_ft_aug dataset=<preset> explain=true` lists every value and its source.
description: "MVP finetuned + Flare fusion + BatchNorm1d + MLP head, random shift (pad 12 at 256 px)"
policy:
  type: mvp_ft_aug
