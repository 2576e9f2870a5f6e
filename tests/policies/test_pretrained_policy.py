"""The PVR / MVP / R3M policy types through LeRobot's factory: frozen encoders stay frozen, finetuned ones
learn, random weights need an explicit option, checkpoints carry the encoder. Small frames (64 px, no
resize) keep the ResNet-50 / ViT-S forwards cheap on CPU."""

from __future__ import annotations

import dataclasses
import json
from types import SimpleNamespace

import pytest
import torch
from lerobot.configs import PreTrainedConfig
from lerobot.policies.factory import (
    get_policy_class,
    make_policy,
    make_policy_config,
    make_pre_post_processors,
)
from lerobot.utils.constants import ACTION
from lfs_policy_helpers import ACTION_DIM, CAMERA, SIZE, random_batch
from safetensors.torch import load_file, save_file
from torch import nn

import lerobot_policy_lfs  # noqa: F401  (import = registration)
from lfs_lerobot.encoders import pretrained
from lfs_lerobot.policies.pretrained.modeling_pretrained import PretrainedEncoderPolicy
from lfs_lerobot.presets import load_preset

TYPES = [f"{e}{s}" for e in ("pvr", "mvp", "r3m", "frozen") for s in ("", "_ft", "_ft_aug")]
SMALL = {"resize_size": SIZE, "crop_size": SIZE}


def build(policy_type: str, weights=None, **overrides) -> PretrainedEncoderPolicy:
    features = {
        CAMERA: {"dtype": "video", "shape": (SIZE, SIZE, 3), "names": ["height", "width", "channels"]},
        ACTION: {"dtype": "float32", "shape": (ACTION_DIM,), "names": None},
    }
    if weights is not None:
        overrides["encoder_weights"] = str(weights)
    cfg = make_policy_config(policy_type, device="cpu", push_to_hub=False, **SMALL, **overrides)
    policy = make_policy(cfg, ds_meta=SimpleNamespace(features=features, stats=None))
    assert isinstance(policy, PretrainedEncoderPolicy)
    return policy


def snapshot(module: nn.Module) -> dict[str, torch.Tensor]:
    return {k: v.clone() for k, v in module.state_dict().items()}


def train_steps(policy: PretrainedEncoderPolicy, steps: int = 2) -> None:
    optimizer = torch.optim.Adam(policy.get_optim_params(), lr=1e-3)
    policy.train()
    for seed in range(steps):
        loss, _ = policy(random_batch(seed=seed))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()


@pytest.mark.parametrize(("policy_type", "kind"), [("r3m", "r3m"), ("mvp", "mvp")])
def test_frozen_encoder_is_unchanged_by_training(policy_type, kind, weight_files):
    policy = build(policy_type, weight_files[kind])
    dim = 2048 if kind == "r3m" else 384
    assert isinstance(policy.input_norm, nn.BatchNorm1d) and policy.input_norm.num_features == 3 * dim
    assert policy.head[0].in_features == 3 * dim and policy.head[-1].out_features == ACTION_DIM
    encoder_before, head_before = snapshot(policy.encoder), snapshot(policy.head)
    train_steps(policy)
    assert not policy.encoder.training and policy.training  # eval mode whatever policy.train() says
    # No gradients anywhere in the encoder (MVP: its final LayerNorm too).
    assert all(not p.requires_grad and p.grad is None for p in policy.encoder.parameters())
    encoder_ids = {id(p) for p in policy.encoder.parameters()}
    assert not encoder_ids & {id(p) for p in policy.get_optim_params()}
    after = policy.encoder.state_dict()
    assert all(torch.equal(v, after[k]) for k, v in encoder_before.items())  # BatchNorm statistics included
    assert any(not torch.equal(v, policy.head.state_dict()[k]) for k, v in head_before.items())


@pytest.mark.parametrize(("policy_type", "kind"), [("r3m_ft", "r3m"), ("mvp_ft_aug", "mvp")])
def test_finetuned_encoder_learns(policy_type, kind, weight_files):
    policy = build(policy_type, weight_files[kind])
    assert policy.shift_pad == (3 if policy_type.endswith("_aug") else 0)  # 12 px at 256 -> 3 at 64
    before = snapshot(policy.encoder)
    train_steps(policy, steps=1)
    assert policy.encoder.training
    after = policy.encoder.state_dict()
    changed = [k for k, v in before.items() if not torch.equal(v, after[k])]
    assert any(k.endswith("weight") for k in changed)
    if kind == "r3m":  # finetuning trains BatchNorm too
        assert any(k.endswith("running_mean") for k in changed)


def test_random_weights_need_an_explicit_option(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path / "home"))
    spec = pretrained.ENCODERS["r3m"]  # the published link, dead: the default download fails
    dead = dataclasses.replace(spec.parts[0], url=(tmp_path / "dead-link").as_uri())
    monkeypatch.setitem(pretrained.ENCODERS, "r3m", dataclasses.replace(spec, parts=(dead,)))
    with pytest.raises(FileNotFoundError, match="encoder_weights=PATH"):
        build("r3m")  # never a silent random init
    policy = build("r3m", random_weights=True)
    assert "random_weights=true" in capsys.readouterr().err
    policy.save_pretrained(tmp_path / "ckpt")
    assert json.loads((tmp_path / "ckpt" / "config.json").read_text())["random_weights"] is True


def test_checkpoint_is_self_contained_and_strict(weight_files, tmp_path):
    weights = tmp_path / "r3m_50.pt"
    weights.write_bytes(weight_files["r3m"].read_bytes())
    policy = build("r3m", weights)
    train_steps(policy)
    policy.eval()
    batch = random_batch(seed=7)
    with torch.no_grad():
        expected = policy.predict(batch)
    policy.save_pretrained(tmp_path / "ckpt")
    weights.unlink()  # the checkpoint alone must suffice
    loaded = get_policy_class("r3m").from_pretrained(tmp_path / "ckpt")
    assert loaded.config.encoder_weights == str(weights) and not loaded.training
    with torch.no_grad():
        assert torch.equal(loaded.predict(batch), expected)
    state = load_file(tmp_path / "ckpt" / "model.safetensors")
    assert any(k.startswith("encoder.backbone.layer4") for k in state)
    del state["encoder.backbone.layer4.2.conv3.weight"]
    save_file(state, tmp_path / "ckpt" / "model.safetensors")
    with pytest.raises(RuntimeError, match="layer4.2.conv3.weight"):
        get_policy_class("r3m").from_pretrained(tmp_path / "ckpt")


def test_select_action_keeps_the_lfs_frame_history(weight_files):
    policy = build("r3m", weight_files["r3m"])
    policy.eval()
    frames = torch.rand(3, 1, 3, SIZE, SIZE, generator=torch.Generator().manual_seed(3))
    policy.reset()
    actions = [policy.select_action({CAMERA: frames[t]}) for t in range(3)]
    with torch.no_grad():
        expected = policy.predict({CAMERA: frames[[0, 1, 2]].transpose(0, 1)})
        first = policy.predict({CAMERA: frames[0]})
    assert torch.allclose(actions[2], expected, atol=1e-5) and torch.allclose(actions[0], first, atol=1e-5)


def test_types_presets_and_processors():
    for policy_type in TYPES:
        preset = load_preset("policy", policy_type)["policy"]
        assert preset["type"] == policy_type
        cfg = make_policy_config(policy_type, device="cpu")
        assert cfg.finetune == ("_ft" in policy_type)
        assert cfg.augmentation == ("shift" if policy_type.endswith("_aug") else "none")
        # Frozen + cache: the loader serves the current frame only, the stack comes from the cache.
        assert cfg.observation_delta_indices == (None if not cfg.finetune else [-2, -1, 0])
        assert cfg.stack_offsets == [-2, -1, 0]
        assert PreTrainedConfig.get_choice_class(policy_type).__name__.endswith("Config")
        assert get_policy_class(policy_type).name == policy_type
    cfg = make_policy_config("r3m", device="cpu")
    cfg.input_features, cfg.output_features = {}, {}
    pre, post = make_pre_post_processors(cfg)
    assert {"DeviceProcessorStep", "NormalizerProcessorStep"} <= {type(s).__name__ for s in pre.steps}


def test_config_validation():
    with pytest.raises(ValueError, match="augmentation needs"):
        make_policy_config("r3m", augmentation="shift")
    with pytest.raises(ValueError, match="PVR option"):
        make_policy_config("r3m", pvr_fused=True)
    with pytest.raises(ValueError, match="Unknown augmentation"):
        make_policy_config("pvr_ft_aug", augmentation="jitter")
    assert make_policy_config("pvr", pvr_fused=True).encoder_name == "pvr_fused"
    with pytest.raises(ValueError, match="Unknown encoder 'resnet18'"):
        make_policy_config("frozen", encoder="resnet18")
    with pytest.raises(ValueError, match="encoder_feature=cls: an hf: encoder's"):
        make_policy_config("frozen", encoder="timm:resnet18", encoder_feature="cls")
    with pytest.raises(ValueError, match="needs an encoder"):
        build("frozen")  # the frozen types' encoder has no default
    assert make_policy_config("frozen_ft_aug", encoder="r3m").augmentation == "shift"
