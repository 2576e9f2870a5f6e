# LfS with random shift + strong color jitter (the paper's robustness experiments).
# Only what differs from the defaults (LfsJitterConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=lfs_jitter dataset=<preset> explain=true` lists every value and its source.
description: "LfS ConvNet + Flare fusion + MLP head, random shift + color jitter (per sample, shared by its stack)"
policy:
  type: lfs_jitter
