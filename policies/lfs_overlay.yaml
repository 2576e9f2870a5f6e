# LfS with random shift + random overlay (SODA/SVEA: blend with an out-of-domain image).
# Only what differs from the defaults (LfsOverlayConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=lfs_overlay dataset=<preset> explain=true` lists every value and its source.
description: "LfS ConvNet + Flare fusion + MLP head, random shift + random overlay (alpha 0.5)"
policy:
  type: lfs_overlay
