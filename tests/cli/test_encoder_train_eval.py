"""Bring your own representation through `lerobot train` / `lerobot eval` (LeRobot's own scripts): a timm
model (a local weight file; random weights), a tiny transformers ViT in a folder and a researcher's
factory module, each frozen (feature cache) and finetuned; the checkpoint alone evaluates (the weight
file, the folder gone; `lerobot eval` for the frozen variants, which records the encoder, LeRobot's eval loop
in this process for the finetuned ones). Wrong encoders are one error line, exit 2."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import sys

import pytest
from encoder_files import save_tiny_vit, timm_weights, write_factories

from lfs_lerobot.cli import main
from lfs_lerobot.hashing import sha256_file

SMALL = ["--policy.crop_size=32"]  # the encoders' own resize ratio kept, 32 px crops on CPU


@pytest.fixture
def lab(tmp_path, monkeypatch):
    """lab_encoders.py, importable here and in lerobot-train / lerobot-eval (PYTHONPATH)."""
    folder = tmp_path / "lab"
    folder.mkdir()
    write_factories(folder)
    monkeypatch.syspath_prepend(str(folder))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(folder), os.environ.get("PYTHONPATH", "")]))
    yield folder
    sys.modules.pop("lab_encoders", None)


def train(run_dir, root, policy, *extra):
    return main(["train", f"policy={policy}", "dataset=dmc_reacher_easy", f"root={root}", "steps=2",
                 "batch_size=4", "num_workers=0", f"output_dir={run_dir}", "eval_episodes=1", "device=cpu",
                 "protocol=final", *extra])


def evaluate(run_dir, out_dir):
    """`lerobot eval` of the run's checkpoint: the provenance it records."""
    assert main(["eval", f"policy={run_dir}", "episodes=1", f"output_dir={out_dir}", "device=cpu"]) == 0
    assert json.loads((out_dir / "eval_info.json").read_text())["overall"]["n_episodes"] == 1
    return json.loads((out_dir / "provenance.json").read_text())


def evaluate_here(run_dir, dataset):
    """The checkpoint loaded afresh and evaluated by LeRobot's eval loop in this process (what `lerobot eval`
    runs, without starting lerobot-eval again: the frozen variant of each test does that)."""
    from lfs_lerobot.dataset_meta import read_metadata
    from lfs_lerobot.evaluation import Evaluator

    with Evaluator(read_metadata(dataset)["env"], episodes=1, seed=1000) as evaluator:
        assert evaluator.evaluate(model_dir(run_dir))["overall"]["n_episodes"] == 1


def model_dir(run_dir):
    return run_dir / "checkpoints" / "last" / "pretrained_model"


pytestmark = pytest.mark.slow


@pytest.mark.parametrize("policy", ["frozen", "frozen_ft"])
def test_timm_encoder_with_a_local_weight_file(policy, tmp_path, tiny_reacher_dataset):
    weights = tmp_path / "test_resnet.safetensors"
    timm_weights(weights, seed=1)
    cache, run = tmp_path / "cache", tmp_path / "run"
    assert train(run, tiny_reacher_dataset, policy, "encoder=timm:test_resnet", f"encoder_weights={weights}",
                 f"--policy.feature_cache_dir={cache}", *SMALL) == 0
    config = json.loads((model_dir(run) / "config.json").read_text())
    assert config["type"] == policy and config["encoder"] == "timm:test_resnet"
    record = json.loads((model_dir(run) / "encoder.json").read_text())
    assert record["source"] == "timm" and record["license"] == "apache-2.0" and not record["random_weights"]
    assert record["weights_files"] == [{"path": str(weights), "sha256": sha256_file(weights)}]
    assert record["preprocessing"]["crop"] == 32 and record["feature_dim"] == 96
    if policy == "frozen":  # one embedding of the dataset, keyed by the encoder
        (folder,) = [p for p in cache.iterdir() if not p.name.startswith(".")]
        fields = json.loads((folder / "manifest.json").read_text())["fields"]
        assert fields["encoder"] == "timm:test_resnet" and fields["source"] == "timm"
    else:
        assert not cache.exists()
    protocol = json.loads((run / "protocol.json").read_text())
    assert protocol["provenance"]["encoder"]["weights_sha256"] == record["weights_sha256"]
    weights.unlink()  # the checkpoint alone
    if policy == "frozen":
        assert evaluate(run, tmp_path / "eval")["encoder"] == record
    else:
        evaluate_here(run, tiny_reacher_dataset)


def test_timm_encoder_finetuned_with_random_weights(tmp_path, tiny_reacher_dataset, capfd):
    run = tmp_path / "run"
    assert train(run, tiny_reacher_dataset, "frozen_ft_aug", "encoder=timm:test_resnet",
                 "random_weights=true", *SMALL) == 0
    assert "random_weights=true" in capfd.readouterr().err
    record = json.loads((model_dir(run) / "encoder.json").read_text())
    config = json.loads((model_dir(run) / "config.json").read_text())
    assert record["random_weights"] and config["augmentation"] == "shift"
    assert evaluate(run, tmp_path / "eval")["encoder"]["random_weights"]


@pytest.mark.parametrize("policy", ["frozen", "frozen_ft"])
def test_hf_encoder_from_a_folder(policy, tmp_path, tiny_reacher_dataset):
    folder = tmp_path / "tiny-vit"
    save_tiny_vit(folder)
    run = tmp_path / "run"
    assert train(run, tiny_reacher_dataset, policy, f"encoder=hf:{folder}", "encoder_feature=cls",
                 f"--policy.feature_cache_dir={tmp_path / 'cache'}") == 0
    record = json.loads((model_dir(run) / "encoder.json").read_text())
    assert record["source"] == "hf" and record["feature"] == "cls"
    assert record["hf_config"]["hidden_size"] == 32
    assert record["license"] == "apache-2.0" and record["preprocessing"]["crop"] == 32
    shutil.rmtree(folder)  # evaluation rebuilds the model from the checkpoint's record
    if policy == "frozen":
        assert evaluate(run, tmp_path / "eval")["encoder"]["encoder"] == f"hf:{folder}"
    else:
        evaluate_here(run, tiny_reacher_dataset)


@pytest.mark.parametrize("policy", ["frozen", "frozen_ft"])
def test_a_researchers_factory(policy, lab, tmp_path, tiny_reacher_dataset):
    run = tmp_path / "run"
    assert train(run, tiny_reacher_dataset, policy, "encoder=lab_encoders:make",
                 f"--policy.feature_cache_dir={tmp_path / 'cache'}") == 0
    record = json.loads((model_dir(run) / "encoder.json").read_text())
    assert record["source"] == "module" and record["license"] == "MIT" and record["feature_dim"] == 8
    assert record["code_sha256"] == sha256_file(lab / "lab_encoders.py")
    if policy == "frozen":
        assert evaluate(run, tmp_path / "eval")["encoder"]["encoder"] == "lab_encoders:make"
    else:
        evaluate_here(run, tiny_reacher_dataset)


def one_error(capsys) -> str:
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    assert "Equivalent LeRobot command" not in out  # nothing started
    return lines[0]


def test_wrong_encoders_are_one_line_and_exit_2(lab, tmp_path, tiny_reacher_dataset, capsys, monkeypatch):
    run = tmp_path / "run"
    assert train(run, tiny_reacher_dataset, "frozen", "encoder=timm:no_such_net") == 2
    assert "has no model 'no_such_net'" in one_error(capsys)
    assert train(run, tiny_reacher_dataset, "frozen", "encoder=lab_encoders:wrong_shape") == 2
    assert "maps a (2, 3, 16, 16) batch to (2, 2, 14, 14), not (2, 2)" in one_error(capsys)
    assert train(run, tiny_reacher_dataset, "frozen", "encoder=timm:test_resnet") == 2  # offline, no file
    assert "could not load the pretrained weights of test_resnet" in one_error(capsys)
    assert train(run, tiny_reacher_dataset, "frozen") == 2
    assert "policy=frozen needs encoder=" in one_error(capsys)
    assert train(run, tiny_reacher_dataset, "r3m", "encoder=timm:test_resnet") == 2
    assert "r3m has its own" in one_error(capsys)
    assert train(run, tiny_reacher_dataset, "frozen", "encoder=lab_encoders:make", "random_weights=true") == 2
    assert "what its factory builds" in one_error(capsys)
    assert not run.exists()
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "transformers" else find_spec(name, *a))
    assert train(run, tiny_reacher_dataset, "frozen", f"encoder=hf:{tmp_path}") == 2
    assert "pip install 'lerobot_policy_lfs[hf]'" in one_error(capsys)
