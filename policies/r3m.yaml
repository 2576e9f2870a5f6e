# R3M, frozen (ResNet-50, Ego4D; MIT): the paper's R3M row. Every frame is embedded once into the
# feature cache; the head trains on the stored features.
# Only what differs from the defaults (R3mConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=r3m dataset=<preset> explain=true` lists every value and its source.
description: "Frozen R3M (2048-d) + Flare fusion + BatchNorm1d + MLP head"
policy:
  type: r3m
