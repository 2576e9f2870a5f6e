# MVP, frozen (MAE ViT-S/16, HOI; non-commercial): the paper's MVP row. Every frame is embedded once into the
# feature cache; the head trains on the stored features.
# Only what differs from the defaults (MvpConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=mvp dataset=<preset> explain=true` lists every value and its source.
description: "Frozen MVP (384-d CLS token) + Flare fusion + BatchNorm1d + MLP head"
policy:
  type: mvp
