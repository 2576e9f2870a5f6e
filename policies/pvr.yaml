# PVR, frozen (MoCo-v2 ResNet-50, ImageNet; CC BY-NC 4.0): the paper's PVR row. Every frame is embedded once into the
# feature cache; the head trains on the stored features.
# Only what differs from the defaults (PvrConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=pvr dataset=<preset> explain=true` lists every value and its source.
description: "Frozen PVR (2048-d conv5 (pvr_fused: true for the 6262-d multi-layer variant)) + Flare fusion + BatchNorm1d + MLP head"
policy:
  type: pvr
