"""`lerobot study`: policies x seeds through the real collect/train/eval path, tabulated."""

import json

import pytest
import yaml
from support import assert_versions, expected_checkpoint_sha256, expected_fingerprint

from lfs_lerobot import presets
from lfs_lerobot.cli import main

pytestmark = pytest.mark.slow

TINY_STUDY = {
    "description": "tiny study", "dataset": "dmc_reacher_easy",
    "collect": {"episodes": 2, "image_size": 32, "episode_length": 12},
    "train": {"epochs": 1, "eval_every_epochs": 1, "eval_episodes": 1, "batch_size": 8, "num_workers": 0},
    "policies": ["lfs", "lfs_aug"], "seeds": [1, 2],
}


def test_study_trains_every_policy_and_seed_and_tabulates(tmp_path, monkeypatch, capsys):
    studies = tmp_path / "studies"  # a real preset file, found as `study=tiny` like the shipped ones
    studies.mkdir()
    (studies / "tiny.yaml").write_text(yaml.safe_dump(TINY_STUDY))
    shipped = presets.preset_dir
    monkeypatch.setattr(presets, "preset_dir", lambda kind: studies if kind == "study" else shipped(kind))
    out = tmp_path / "study"
    args = ["study", "study=tiny", f"output_dir={out}", f"root={tmp_path / 'data'}", "device=cpu"]
    assert main(args) == 0
    written = json.loads((out / "study.json").read_text())
    results = written["results"]
    assert sorted(results) == ["lfs", "lfs_aug"] and all(len(runs) == 2 for runs in results.values())
    data = tmp_path / "data"
    assert written["provenance"]["dataset_fingerprint"] == expected_fingerprint(data)
    assert_versions(written["provenance"]["versions"])
    for policy, runs in results.items():
        for seed, run in zip((1, 2), runs, strict=True):
            model = out / f"{policy}-seed{seed}" / "checkpoints" / f"{run['evaluations'][-1]['step']:06d}"
            assert run["evaluations"][-1]["checkpoint_sha256"] == expected_checkpoint_sha256(
                model / "pretrained_model")
            assert run["provenance"]["eval_seeds"] == [1000]
            assert run["provenance"]["dataset_fingerprint"] == expected_fingerprint(data)
    markdown = (out / "study.md").read_text()
    assert "| lfs_aug |" in markdown and "seed 2" in markdown
    # A second run reuses the finished runs (no training: the run folders are untouched).
    stamp = (out / "lfs-seed1" / "protocol.json").stat().st_mtime_ns
    capsys.readouterr()
    assert main(args) == 0
    assert (out / "lfs-seed1" / "protocol.json").stat().st_mtime_ns == stamp
    assert "lerobot-train" not in capsys.readouterr().out
