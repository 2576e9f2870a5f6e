"""Checkpoints trained before the redesign still load: an lfs_aug `config.json` exactly as `lerobot train`
wrote it then (64 px reacher, 2 steps), and the state-dict keys and shapes of its `model.safetensors`."""

from __future__ import annotations

import json

import torch
from lerobot.configs.policies import PreTrainedConfig
from lerobot.policies.factory import get_policy_class

import lerobot_policy_lfs  # noqa: F401  (registers our policy types)

CONFIG_JSON = (
    '{"type": "lfs_aug", "n_obs_steps": 3, '
    '"input_features": {"observation.images.fixed": {"type": "VISUAL", "shape": [3, 64, 64]}, '
    '"observation.environment_state": {"type": "ENV", "shape": [6]}}, '
    '"output_features": {"action": {"type": "ACTION", "shape": [2]}}, "device": "cpu", '
    '"use_amp": false, "use_peft": false, "push_to_hub": false, "repo_id": null, "private": null, '
    '"tags": null, "license": null, "pretrained_path": null, "pretrained_revision": null, '
    '"image_key": null, "augmentation": "shift", "shift_pad_fraction": 0.046875, "hidden_dim": 256, '
    '"num_hidden_layers": 3, "use_state": false, "lr": 0.001, '
    '"normalization_mapping": {"VISUAL": "IDENTITY", "STATE": "MEAN_STD", "ACTION": "IDENTITY"}, '
    '"crop_fraction": 0.875, "jitter_brightness": 0.4, "jitter_contrast": 0.4, '
    '"jitter_saturation": 0.4, "jitter_hue": 0.5, "overlay_alpha": 0.5, "overlay_dir": null, '
    '"overlay_max_images": 1000, "num_conv_layers": 5, "num_filters": 32}'
)
STATE_SHAPES = {
    "encoder.net.0.bias": [32], "encoder.net.0.weight": [32, 3, 3, 3], "encoder.net.1.bias": [32],
    "encoder.net.1.num_batches_tracked": [], "encoder.net.1.running_mean": [32],
    "encoder.net.1.running_var": [32], "encoder.net.1.weight": [32], "encoder.net.10.bias": [32],
    "encoder.net.10.num_batches_tracked": [], "encoder.net.10.running_mean": [32],
    "encoder.net.10.running_var": [32], "encoder.net.10.weight": [32], "encoder.net.12.bias": [32],
    "encoder.net.12.weight": [32, 32, 3, 3], "encoder.net.13.bias": [32],
    "encoder.net.13.num_batches_tracked": [], "encoder.net.13.running_mean": [32],
    "encoder.net.13.running_var": [32], "encoder.net.13.weight": [32], "encoder.net.3.bias": [32],
    "encoder.net.3.weight": [32, 32, 3, 3], "encoder.net.4.bias": [32],
    "encoder.net.4.num_batches_tracked": [], "encoder.net.4.running_mean": [32],
    "encoder.net.4.running_var": [32], "encoder.net.4.weight": [32], "encoder.net.6.bias": [32],
    "encoder.net.6.weight": [32, 32, 3, 3], "encoder.net.7.bias": [32],
    "encoder.net.7.num_batches_tracked": [], "encoder.net.7.running_mean": [32],
    "encoder.net.7.running_var": [32], "encoder.net.7.weight": [32], "encoder.net.9.bias": [32],
    "encoder.net.9.weight": [32, 32, 3, 3], "head.0.bias": [256], "head.0.weight": [256, 384],
    "head.2.bias": [256], "head.2.weight": [256, 256], "head.4.bias": [256], "head.4.weight": [256, 256],
    "head.6.bias": [2], "head.6.weight": [2, 256],
}


def test_an_old_config_loads_with_the_same_fields_and_values(tmp_path):
    (tmp_path / "config.json").write_text(CONFIG_JSON)
    config = PreTrainedConfig.from_pretrained(tmp_path)
    assert type(config).__name__ == "LfsAugConfig"
    config.save_pretrained(tmp_path / "saved_again")  # what lerobot-train writes today
    again = json.loads((tmp_path / "saved_again" / "config.json").read_text())
    # Fields added since, at their defaults: square frames at or below 256 px are used as they are;
    # the ConvNet trains uncompiled (a speed switch of `lerobot train`, no change to the model).
    assert again == {**json.loads(CONFIG_JSON), "image_size": None, "compile_encoder": False}
    assert config.frame_side == 64


def test_the_policy_it_builds_takes_the_old_weights_strictly(tmp_path):
    (tmp_path / "config.json").write_text(CONFIG_JSON)
    config = PreTrainedConfig.from_pretrained(tmp_path)
    policy = get_policy_class(config.type)(config)
    assert {k: list(v.shape) for k, v in policy.state_dict().items()} == STATE_SHAPES
    dtypes = {k: v.dtype for k, v in policy.state_dict().items()}
    old_weights = {k: torch.zeros(shape, dtype=dtypes[k]) for k, shape in STATE_SHAPES.items()}
    policy.load_state_dict(old_weights, strict=True)
