"""`lerobot study` with an encoder beside an LfS policy (`policies: [lfs_aug, timm:resnet18]`, random
weights: nothing is downloaded), then `lerobot report`: each run records its encoder, and the report
labels its row with the encoder's weights hash and license."""

import json

import pytest
import yaml
from support import study_presets_in

from lfs_lerobot.cli import main

pytestmark = pytest.mark.slow

STUDY = {
    "description": "lfs_aug vs a timm encoder", "dataset": "dmc_reacher_easy",
    "collect": {"episodes": 2, "image_size": 32, "episode_length": 12, "render_quality": "fast"},
    # random_weights: for the encoder entries only (lfs_aug takes no encoder keys)
    "train": {"epochs": 1, "eval_every_epochs": 1, "eval_episodes": 1, "batch_size": 8, "num_workers": 0,
              "random_weights": True},
    "policies": ["lfs_aug", "timm:resnet18"], "seeds": [1],
}


def test_a_study_of_lfs_and_a_timm_encoder_reports_the_encoder(tmp_path, monkeypatch, capsys):
    studies = study_presets_in(tmp_path / "studies", monkeypatch)
    (studies / "tiny_encoders.yaml").write_text(yaml.safe_dump(STUDY))
    out = tmp_path / "study"
    assert main(["study", "study=tiny_encoders", f"output_dir={out}", f"root={tmp_path / 'data'}",
                 "device=cpu"]) == 0
    results = json.loads((out / "study.json").read_text())["results"]
    assert list(results) == ["lfs_aug", "timm:resnet18"]
    (timm_run,), (lfs_run,) = results["timm:resnet18"], results["lfs_aug"]
    record = timm_run["provenance"]["encoder"]
    assert record["encoder"] == "timm:resnet18" and record["random_weights"] and record["feature_dim"] == 512
    assert record["license"] == "apache-2.0" and record["preprocessing"]["crop"] == 224  # timm's own config
    assert "encoder" not in lfs_run["provenance"]
    config = out / "timm_resnet18-seed1" / "checkpoints" / "last" / "pretrained_model" / "config.json"
    assert json.loads(config.read_text())["type"] == "frozen"
    assert "| timm:resnet18 |" in (out / "study.md").read_text()
    capsys.readouterr()
    assert main(["report", "studies=tiny_encoders", f"study_dirs={out}", f"output_dir={tmp_path / 'report'}",
                 "name=tiny"]) == 0
    text = (tmp_path / "report" / "tiny.md").read_text()
    label = f"timm:resnet18 (random weights sha256 {record['weights_sha256'][:12]}; license: apache-2.0)"
    timm, aug = timm_run["top_k_mean"], lfs_run["top_k_mean"]  # one seed each: no interval
    row = f" | {label} | {timm:.1f} | {timm - aug:.1f} | 1 |"
    assert any(line.startswith("| dmc_reacher_easy | ") and line.endswith(row) for line in text.splitlines())
