"""Failures after the values are well-formed: each one message a user sees (exit code 2, no traceback),
and the dataset or run folder that was there before is unchanged, byte for byte, and still loads."""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import shutil
import sys
import types
from pathlib import Path

import pytest
from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.datasets import LeRobotDataset
from lerobot.policies.factory import get_policy_class, make_policy_config
from support import fails, reacher_plan, snapshot

import lerobot_policy_lfs  # noqa: F401  (registers our policy types)
from lfs_lerobot import presets
from lfs_lerobot.collect import _prepare_staging, _staging_dir
from lfs_lerobot.envs.configuration_envs import LfsAdroitEnvConfig, LfsDmcEnvConfig
from lfs_lerobot.optional import robot_packages
from lfs_lerobot.oracles.cache import cache_path
from lfs_lerobot.oracles.sac import SacOracle
from lfs_lerobot.robot.robot_preset import robot_fields


@pytest.fixture
def dataset(tiny_reacher_dataset, tmp_path) -> Path:
    """A copy of the tiny reacher dataset (a failure must leave it as it was)."""
    return shutil.copytree(tiny_reacher_dataset, tmp_path / "reacher")


def assert_unchanged_and_loads(folder: Path, before: dict[str, str]) -> None:
    assert snapshot(folder) == before
    assert LeRobotDataset("lfs/dmc_reacher_easy", root=folder, video_backend="pyav").meta.total_episodes == 2


def test_a_camera_the_dataset_does_not_have(dataset, tmp_path, capsys):
    before = snapshot(dataset)
    line = fails(capsys, "train", "policy=lfs", "dataset=dmc_reacher_easy", f"root={dataset}", "camera=wrist",
                 f"output_dir={tmp_path / 'run'}")
    assert "camera=wrist: the dataset" in line and "has cameras fixed; pass one of them" in line
    assert_unchanged_and_loads(dataset, before)
    assert not (tmp_path / "run").exists()


def test_collecting_over_a_dataset_with_other_settings(dataset, capsys):
    before = snapshot(dataset)
    line = fails(capsys, "collect", "dataset=dmc_reacher_easy", f"root={dataset}", "episodes=3",
                 "image_size=32", "episode_length=12", "workers=1")
    assert "A dataset with other settings already exists" in line and "episodes: there 2, requested 3" in line
    assert_unchanged_and_loads(dataset, before)
    assert not _staging_dir(dataset).exists()


def test_a_folder_that_is_not_a_dataset(tmp_path, capsys):
    folder = tmp_path / "notes"
    folder.mkdir()
    (folder / "todo.txt").write_text("keep me")
    line = fails(capsys, "collect", "dataset=dmc_reacher_easy", f"root={folder}", "episodes=1")
    assert "exists but is not a dataset made by `lerobot collect`" in line
    line = fails(capsys, "train", "policy=lfs", "dataset=dmc_reacher_easy", f"root={folder}")
    assert f"root={folder}: not a dataset of preset 'dmc_reacher_easy'" in line and "lerobot collect" in line
    assert snapshot(folder) == {"todo.txt": hashlib.sha256(b"keep me").hexdigest()}


def test_resuming_an_interrupted_collection_with_other_settings(tmp_path, capsys):
    root = tmp_path / "reacher"
    _prepare_staging(reacher_plan(root, episodes=3))  # what an interrupted 3-episode collection leaves
    staged = snapshot(_staging_dir(root))
    line = fails(capsys, "collect", "dataset=dmc_reacher_easy", f"root={root}", "episodes=2", "image_size=32",
                 "episode_length=12", "render_quality=fast")
    assert "An interrupted collection with other settings is staged" in line
    assert "episodes: staged 3, requested 2" in line and "delete" in line
    assert snapshot(_staging_dir(root)) == staged and not root.exists()


def _policy_checkpoint(folder: Path, camera: str, actions: int) -> Path:
    """A real (untrained) lfs checkpoint reading one camera, saved as LeRobot saves them."""
    config = make_policy_config("lfs", device="cpu", push_to_hub=False)
    config.input_features = {f"observation.images.{camera}": PolicyFeature(FeatureType.VISUAL, (3, 32, 32))}
    config.output_features = {"action": PolicyFeature(FeatureType.ACTION, (actions,))}
    get_policy_class("lfs")(config).save_pretrained(folder)
    return folder


def test_a_camera_the_policy_was_not_trained_on(tmp_path, tiny_walker_dataset, capsys):
    model = _policy_checkpoint(tmp_path / "model", "fixed", actions=3)
    before = snapshot(model)
    line = fails(capsys, "eval", f"policy={model}", "dataset=dmc_walker_stand", f"root={tiny_walker_dataset}")
    assert "reads observation.images.fixed, but the evaluation env renders observation.images.side" in line
    line = fails(capsys, "eval", f"policy={model}", "robot=xarm7_sim", "task=reach", "trials=1",
                 "episode_length=2")
    assert "not this robot's camera observation.images.front; set the robot preset's camera_name" in line
    assert snapshot(model) == before


def test_a_missing_or_damaged_checkpoint(tmp_path, capsys):
    model = _policy_checkpoint(tmp_path / "run" / "checkpoints" / "last" / "pretrained_model", "fixed", 2)
    weights = model / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[:-1000])
    before = snapshot(tmp_path / "run")
    line = fails(capsys, "eval", f"policy={tmp_path / 'run'}")
    assert "cannot be loaded: its model.safetensors is damaged" in line and "train it again" in line
    weights.unlink()
    assert "it has no model.safetensors" in fails(capsys, "eval", f"policy={tmp_path / 'run'}")
    assert "no trained policy there" in fails(capsys, "eval", f"policy={tmp_path / 'elsewhere'}")
    gone = "checkpoints/last/pretrained_model/model.safetensors"
    assert snapshot(tmp_path / "run") == {k: v for k, v in before.items() if k != gone}


def test_unknown_task_names_list_the_valid_ones():
    with pytest.raises(ValueError, match="Unknown DMControl task 'reacher_medium'. Valid tasks: .*reacher_"):
        LfsDmcEnvConfig(task="reacher_medium")
    with pytest.raises(ValueError, match="Unknown Adroit task 'door'. Valid tasks: .*pen.*relocate"):
        LfsAdroitEnvConfig(task="door")


def test_a_damaged_oracle_cache(tmp_path, capsys, monkeypatch):
    # As where no actor ships for these settings (walker_stand's does): the cache is what gets read.
    monkeypatch.setattr("lfs_lerobot.oracles.sac.shipped_actor", lambda settings: None)
    oracle = presets.load_preset("dataset", "dmc_walker_stand")["oracle"]
    settings = {k: oracle[k] for k in ("task", "steps", "seed", "action_repeat", "episode_length")}
    cached = cache_path("sac", {**settings, "version": SacOracle.version})
    cached.parent.mkdir(parents=True, exist_ok=True)
    cached.write_bytes(b"PK\x03\x04 half a zip")  # a torch file cut short
    root = tmp_path / "walker"
    line = fails(capsys, "collect", "dataset=dmc_walker_stand", f"root={root}", "episodes=1", "image_size=32",
                 "episode_length=12")
    assert f"The cached oracle {cached} is damaged" in line and "Delete that file" in line
    assert cached.read_bytes() == b"PK\x03\x04 half a zip"  # not deleted behind the user's back
    assert not root.exists() and not _staging_dir(root).exists()
    cached.unlink()


def test_offline_without_the_dapg_expert_or_with_the_wrong_file(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    root = tmp_path / "pen"
    line = fails(capsys, "collect", "dataset=adroit_pen", f"root={root}", "episodes=1", "image_size=32")
    assert "this machine is offline" in line and "oracle_path=<file>" in line
    assert not root.exists() and not _staging_dir(root).exists()
    wrong = tmp_path / "pen-v0.pickle"
    wrong.write_bytes(b"something else")
    line = fails(capsys, "collect", "dataset=adroit_pen", f"root={root}", f"oracle_path={wrong}")
    assert "refusing to load it" in line and not root.exists()  # oracle_path= works: test_adroit.py


def test_a_missing_teleoperator_package_is_one_message_with_its_install_command(tmp_path, capsys,
                                                                               monkeypatch):
    root = tmp_path / "pick"
    args = ["record", "robot=xarm7_sim", "task=pick", "teleop=spacemouse", f"root={root}", "episodes=1"]
    monkeypatch.setitem(sys.modules, "pyspacemouse", None)  # not importable, even where it is installed
    line = fails(capsys, *args)
    assert "teleop=spacemouse needs the Python package pyspacemouse" in line and "pip install" in line
    assert not root.exists()


def _loopback_xarm7(tmp_path: Path, monkeypatch) -> None:
    """robot=xarm7 read from a copy of its preset whose arm address is loopback: should anything get as
    far as connecting, it reaches no real arm (and the SDK boundary is faked besides)."""
    text = (presets.preset_dir("robot") / "xarm7.yaml").read_text()
    assert "ip: 192.168.1.185" in text
    folder = tmp_path / "robot_cfg"
    folder.mkdir()
    (folder / "xarm7.yaml").write_text(text.replace("ip: 192.168.1.185", "ip: 127.0.0.1"))
    real = presets.preset_dir
    monkeypatch.setattr(presets, "preset_dir", lambda kind: folder if kind == "robot" else real(kind))


def _module(name: str) -> types.ModuleType:
    """A module `importlib.util.find_spec` finds (it reads the `__spec__` of what sys.modules holds)."""
    module = types.ModuleType(name)
    module.__spec__ = importlib.machinery.ModuleSpec(name, None)
    return module


@pytest.mark.parametrize("missing, install", [
    ("xarm", "pip install xarm-python-sdk"), ("pyrealsense2", "pip install 'lerobot_policy_lfs[realsense]'")])
def test_the_real_arm_presets_packages_are_checked_before_anything_connects(missing, install, tmp_path,
                                                                            capsys, monkeypatch):
    """With one of robot=xarm7's packages missing, `lerobot record` and `lerobot eval` exit 2 with its
    install line, and neither starts lerobot-record nor constructs the arm's XArmAPI."""
    assert robot_packages(robot_fields("xarm7", "reach")) == ["xarm", "pyrealsense2"]
    _loopback_xarm7(tmp_path, monkeypatch)
    constructed, started = [], []

    class XArmAPI:  # the arm's SDK, faked: constructing it is connecting to the arm
        def __init__(self, *args, **kwargs):
            constructed.append((args, kwargs))

    sdk = {"xarm": _module("xarm"), "xarm.wrapper": _module("xarm.wrapper"),
           "pyrealsense2": _module("pyrealsense2")}
    sdk["xarm.wrapper"].XArmAPI = XArmAPI
    sdk["xarm"].wrapper = sdk["xarm.wrapper"]
    for name, module in sdk.items():  # the missing one: not importable, even where it is installed
        monkeypatch.setitem(sys.modules, name, None if name.split(".")[0] == missing else module)
    assert [importlib.util.find_spec(m) is None for m in ("xarm", "pyrealsense2")] == \
        [missing == "xarm", missing == "pyrealsense2"]
    monkeypatch.setattr("lfs_lerobot.cli.record.run_script", lambda *a, **k: started.append(a) or 1)
    expected = f"needs the Python package {missing}, which is not installed: {install}"

    line = fails(capsys, "record", "robot=xarm7", "task=reach", f"root={tmp_path / 'data'}",
                 "--robot.ip=127.0.0.1")
    assert expected in line
    model = _policy_checkpoint(tmp_path / "model", "front", actions=4)
    line = fails(capsys, "eval", f"policy={model}", "robot=xarm7", "task=reach", "trials=1",
                 f"output_dir={tmp_path / 'eval'}")
    assert expected in line
    assert started == [] and constructed == []
    assert not (tmp_path / "data").exists() and not (tmp_path / "eval").exists()


def test_an_existing_run_folder_is_refused_and_left_as_it_was(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "protocol.json").write_text(json.dumps({"top_k_mean": 1.0}))
    before = snapshot(run)
    line = fails(capsys, "train", "policy=lfs", "dataset=dmc_reacher_easy", f"output_dir={run}")
    assert f"output_dir={run}: it already exists" in line
    assert snapshot(run) == before
