# Any pre-trained encoder, frozen: `lerobot train policy=frozen encoder=timm:resnet18 dataset=...`
# (encoder= is required: timm:<model>, hf:<repo id or folder>, <module>:<factory>; see
# docs/benchmark_your_representation.md). Every frame is embedded once into the feature cache; the head
# trains on the stored features.
# Only what differs from the defaults (FrozenConfig, TrainingConfig, ProtocolConfig):
# `lerobot train policy=frozen encoder=... dataset=<preset> explain=true` lists every value and its source.
description: "Frozen encoder named by encoder= + Flare fusion + BatchNorm1d + MLP head"
policy:
  type: frozen
