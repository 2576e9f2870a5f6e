"""Shipped SAC actors: served without training when the preset's settings match, sha256-checked,
and reproduced by training from scratch (`source: train`)."""

from __future__ import annotations

import hashlib
import json

import pytest
import torch

from lfs_lerobot.analysis.export_sac import export
from lfs_lerobot.hashing import sha256_file
from lfs_lerobot.oracles import shipped
from lfs_lerobot.oracles.factory import make_oracle
from lfs_lerobot.oracles.sac import SacOracle
from lfs_lerobot.presets import UserError, load_preset

# The prior work's DMControl experts (DDPG, eai-vc#14): a shipped actor must reach its task's figure.
DDPG_RETURNS = {"walker_stand": 971.2, "walker_walk": 918.1, "reacher_easy": 963.0, "cheetah_run": 759.2,
                "finger_spin": 743.3}
SPEC = {"kind": "sac", "task": "reacher_easy", "steps": 300, "seed": 0, "episode_length": 50}


@pytest.fixture
def shipped_folder(tmp_path, monkeypatch):
    """A package folder holding one actor exported from a tiny training, and an empty oracle cache."""
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path / "trainer_home"))
    trained = make_oracle({**SPEC, "source": "train"})
    folder = tmp_path / "sac_actors"
    entry = export(trained, returns=[1.0, 3.0], command="test", folder=folder)
    monkeypatch.setattr(shipped, "ACTORS_DIR", folder)
    monkeypatch.setattr("lfs_lerobot.oracles.sac.shipped_actor",
                        lambda settings: shipped.shipped_actor(settings, folder))
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path / "fresh_home"))
    return folder, trained, entry


def test_a_matching_preset_uses_the_shipped_actor_without_training(shipped_folder, monkeypatch, tmp_path):
    folder, trained, entry = shipped_folder

    def no_training(*args, **kwargs):
        raise AssertionError("a shipped actor must not be trained again")

    monkeypatch.setattr("lfs_lerobot.oracles.sac.train_sac", no_training)
    oracle = make_oracle(SPEC)
    assert oracle.path == folder / "reacher_easy.pt" and oracle.describe()["source"] == "shipped"
    assert oracle.sha256 == entry["sha256"] == sha256_file(folder / "reacher_easy.pt")
    assert not (tmp_path / "fresh_home").exists()  # nothing trained, nothing cached
    for name, value in trained.actor.state_dict().items():
        assert torch.equal(oracle.actor.state_dict()[name], value)
    recorded = json.loads((folder / "manifest.json").read_text())["reacher_easy"]
    assert recorded["returns"] == {"mean": 2.0, "min": 1.0, "max": 3.0, "episodes": 2, "first_seed": 1000}
    assert recorded["trainer"]["lr"] == 3e-4 and recorded["settings"]["steps"] == 300


def test_other_settings_train_and_training_from_scratch_reproduces_the_shipped_actor(shipped_folder):
    folder, trained, _ = shipped_folder
    other = make_oracle({**SPEC, "seed": 1})  # no shipped actor for seed 1: trained here
    assert other.describe()["source"] == "train" and other.path.parent != folder
    again = make_oracle({**SPEC, "source": "train"})
    assert again.describe()["source"] == "train" and again.path.parent != folder
    for name, value in trained.actor.state_dict().items():
        assert torch.equal(again.actor.state_dict()[name], value)


def test_a_tampered_shipped_actor_is_refused_with_what_to_do(shipped_folder):
    folder, _, _ = shipped_folder
    weights = torch.load(folder / "reacher_easy.pt", weights_only=True)
    weights["actor"]["net.0.bias"] += 1.0
    torch.save(weights, folder / "reacher_easy.pt")
    with pytest.raises(UserError, match="does not match the sha256.*oracle.source: train"):
        make_oracle(SPEC)


def test_the_package_manifest_matches_its_files_and_the_presets(monkeypatch):
    """The package ships walker_stand's, walker_walk's and cheetah_run's actors at least; every listed
    actor's bytes hash to its recorded sha256, its return over 100 evaluation episodes reaches the task's
    DDPG expert, its settings are those its dataset preset gives SacOracle at the code's version, and
    that preset's oracle is served from the shipped file, never trained."""
    manifest_path = shipped.ACTORS_DIR / shipped.MANIFEST
    assert manifest_path.is_file(), f"the package ships no {manifest_path}"
    entries = json.loads(manifest_path.read_text())
    assert {"walker_stand", "walker_walk", "cheetah_run"} <= entries.keys()
    assert {p.name for p in shipped.ACTORS_DIR.glob("*.pt")} == {e["file"] for e in entries.values()}

    def no_training(*args, **kwargs):
        raise AssertionError("a preset with a shipped actor must not train or use the cache")

    monkeypatch.setattr("lfs_lerobot.oracles.sac.cached_weights", no_training)
    presets = {load_preset("dataset", name)["oracle"]["task"]: load_preset("dataset", name)["oracle"]
               for name in ("dmc_walker_stand", "dmc_walker_walk", "dmc_cheetah_run", "dmc_finger_spin")}
    for task, entry in entries.items():
        path = shipped.ACTORS_DIR / entry["file"]
        assert hashlib.sha256(path.read_bytes()).hexdigest() == entry["sha256"]
        assert entry["returns"]["episodes"] == 100 and entry["returns"]["first_seed"] == 1000
        assert entry["returns"]["mean"] >= DDPG_RETURNS[task], task
        preset = presets[task]
        expected = {k: v for k, v in preset.items() if k not in ("kind", "source")}
        assert entry["settings"] == {**expected, "version": SacOracle.version}
        oracle = make_oracle(preset)
        assert oracle.describe()["source"] == "shipped" and oracle.path == path
        assert oracle.settings()["version"] == SacOracle.version
