"""Pre-trained-encoder policies through LeRobot's own scripts: train -> save -> load -> eval, for a frozen
(cached) and a finetuned policy; the checkpoint must work once the encoder weight file is gone (`lerobot
eval` of the frozen one)."""

import json
import shutil

import pytest
from safetensors import safe_open

from lfs_lerobot.cli import main
from lfs_lerobot.cli.train import lerobot_train_args
from lfs_lerobot.presets import PresetError

pytestmark = pytest.mark.slow
SMALL = ["--policy.resize_size=32", "--policy.crop_size=32"]  # ResNet-50 / ViT-S at 32 px on CPU


def train(run_dir, root, policy, *extra):
    return main(["train", f"policy={policy}", "dataset=dmc_reacher_easy", f"root={root}", "steps=3",
                 "batch_size=4", "num_workers=0", f"output_dir={run_dir}", "eval_episodes=1", "device=cpu",
                 "protocol=final", *extra, *SMALL])


def evaluate(run_dir, out_dir):
    assert main(["eval", f"policy={run_dir}", "episodes=1", f"output_dir={out_dir}", "device=cpu"]) == 0
    return json.loads((out_dir / "eval_info.json").read_text())["overall"]["n_episodes"]


def test_frozen_r3m_with_feature_cache_round_trip(tmp_path, tiny_reacher_dataset, weight_files):
    weights = tmp_path / "r3m_50.pt"
    shutil.copy(weight_files["r3m"], weights)
    cache_dir = tmp_path / "cache"
    run_dir = tmp_path / "run"
    assert train(run_dir, tiny_reacher_dataset, "r3m", f"encoder_weights={weights}",
                 f"--policy.feature_cache_dir={cache_dir}") == 0
    # One embedding of the dataset, made inside lerobot-train (beside it: its lock, the fingerprint memo).
    (cache,) = [p for p in cache_dir.iterdir() if not p.name.startswith(".")]
    assert json.loads((cache / "manifest.json").read_text())["frames"] == 24
    model = run_dir / "checkpoints" / "last" / "pretrained_model"
    config = json.loads((model / "config.json").read_text())
    assert config["type"] == "r3m" and config["encoder_weights"] == str(weights)
    assert config["random_weights"] is False
    with safe_open(model / "model.safetensors", "pt") as f:
        assert "encoder.backbone.conv1.weight" in f.keys()  # noqa: SIM118  (a safe_open handle has no `in`)
    weights.unlink()  # self-contained: lerobot-eval builds the policy from the checkpoint alone
    assert evaluate(run_dir, tmp_path / "eval") == 1


def test_finetuned_mvp_with_random_weights_round_trip(tmp_path, tiny_reacher_dataset, capfd):
    run_dir = tmp_path / "run"
    assert train(run_dir, tiny_reacher_dataset, "mvp_ft_aug", "random_weights=true") == 0
    assert "random_weights=true" in capfd.readouterr().err
    model = run_dir / "checkpoints" / "last" / "pretrained_model"
    config = json.loads((model / "config.json").read_text())
    assert config["type"] == "mvp_ft_aug" and config["finetune"] and config["augmentation"] == "shift"
    assert config["random_weights"] is True  # the run is marked as such
    # lerobot train loaded the saved checkpoint and evaluated it with LeRobot's eval loop (protocol=final);
    # `lerobot eval` of a checkpoint is the r3m test's
    (evaluation,) = json.loads((run_dir / "protocol.json").read_text())["evaluations"]
    assert evaluation["step"] == 3 and evaluation["episodes"] == 1


def test_encoder_keys_map_to_policy_fields(tiny_reacher_dataset, tmp_path, weight_files):
    values = {"policy": "pvr", "dataset": "dmc_reacher_easy", "root": str(tiny_reacher_dataset),
              "encoder_weights": str(weight_files["pvr"])}
    args = lerobot_train_args(values)
    assert f"--policy.encoder_weights={weight_files['pvr']}" in args and "--policy.type=pvr" in args
    args = lerobot_train_args({**values, "random_weights": "true"})
    assert "--policy.random_weights=true" in args
    default = lerobot_train_args({k: v for k, v in values.items() if k != "encoder_weights"} |
                                 {"random_weights": "true"})
    assert "--output_dir=runs/pvr-random-weights-dmc_reacher_easy-seed1000" in default
    with pytest.raises(PresetError, match="pre-trained-encoder policies"):
        lerobot_train_args({**values, "policy": "lfs_aug"})
    with pytest.raises(PresetError, match="no such file"):
        lerobot_train_args({**values, "encoder_weights": str(tmp_path / "missing.pt")})
