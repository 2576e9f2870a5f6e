"""Every key of every `lerobot` subcommand given wrong values (wrong type, out of range, unknown name,
missing or wrong kind of file): exit code 2, one short line about that key, no traceback, nothing run and
nothing written (the cases' files, the working directory, $HF_LEROBOT_HOME).

The bad values are written here per key, independently of the CLI's own tables; a key added to a
subcommand without bad values here fails `test_every_key_of_every_subcommand_has_bad_values`.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest
import torch
from safetensors.torch import save_file

from lfs_lerobot.cli import SUBCOMMANDS, main

MISSING, A_FILE, A_FOLDER, CHECKPOINT = "<missing>", "<file>", "<folder>", "<checkpoint>"

# key -> wrong values, the same meaning in every subcommand unless BAD_IN overrides it.
BAD = {
    "dataset": ["no_such_dataset", "a--b/c"], "policy": ["no_such_policy"], "robot": ["no_such_robot"],
    "study": ["no_such_study"], "augment": ["no_such_policy"],
    "episodes": ["ten", "0", "-3", "2.5"], "workers": ["two", "0"], "seed": ["x", "-1"],
    "steps": ["many", "0"], "epochs": ["1.5", "0"], "batch_size": ["big", "0"], "num_workers": ["-1", "a"],
    "eval_every_epochs": ["0", "b"], "eval_episodes": ["0", "c"], "trials": ["0", "d"],
    "episode": ["-1", "first"],
    "image_size": ["7", "24", "0", "99999", "big"],  # 7: SIGFPE in the video encoder before validation
    "episode_length": ["0", "-5", "long"],
    "action_noise": ["-0.1", "nan", "inf", "loud"], "lr": ["0", "-1e-3", "fast", "nan"],
    "reset_time_s": ["-1", "soon"],
    "keep_only_successful": ["maybe", "2"], "random_weights": ["perhaps"], "serve": ["sometimes"],
    "push": ["later"], "explain": ["verbose"], "frame_cache": ["on-disk"], "resume": ["later"],
    "precision": ["fp16", "BF16", "double"],
    "device": ["tpu", "gpu", "cuda:x"], "protocol": ["best"], "task": ["push"], "teleop": ["joystick"],
    "root": [A_FILE], "output_dir": [A_FILE], "encoder_weights": [MISSING],
    "encoder": ["resnet18", "timm:no_such_model_xyz", "no_such_module_xyz:build", "hf:./no/such/folder",
                "timm:"],
    "encoder_feature": ["pooled", "CLS"],
    "oracle_path": [MISSING, A_FOLDER],
    "save": ["out.txt", f"{MISSING}/out.rrd", A_FOLDER + ".rrd"], "viz": ["out.txt", f"{MISSING}/out.rrd"],
    "repo_id": ["no_slash", "a/b/c"], "camera": [""],
    "studies": ["no_such_study", "reacher_cpu,nope", "reacher_cpu,"], "study_dirs": [A_FILE, f"{A_FOLDER},"],
    "name": ["a/b", "", ".."], "render_quality": ["best", "FAST"],
    "distraction": ["fog", "Video", "color_hard,video"], "background_dir": [MISSING, A_FILE, A_FOLDER],
    "web_port": ["0", "70000", "http"], "grpc_port": ["-1", "65536", "grpc"],
    "seeds": ["one", "1,,2", "1,1", "-1", "1.5", "2,"],
    "policies": ["lfs,", ",", "no_such_policy", "lfs_aug,timm:resnet18 seed=3", "lfs,lfs"],
    "launcher": ["ray", "SLURM"],
    "max_jobs": ["0", "many"], "wait": ["maybe"], "slurm_partition": ["", "gpu queue"],
    "slurm_gpus_per_node": ["-1", "two"], "slurm_cpus_per_task": ["0", "x"], "slurm_time_min": ["0", "1h"],
}
BAD_IN = {
    ("train", "output_dir"): [A_FOLDER, A_FILE],  # train needs a new folder
    ("eval", "policy"): [MISSING, A_FOLDER, CHECKPOINT],  # no checkpoint there; a damaged one
    ("viz", "distraction"): ["fog", "color_hard,fog", "video,"],  # viz takes a list
    ("viz", "episodes"): ["0", "17", "four"],  # seeded episodes shown, at most 16
}
# The required keys, valid, for the other keys' cases (never robot=xarm7: nothing may reach an arm).
BASE = {
    "collect": {"dataset": "dmc_reacher_easy"},
    "train": {"policy": "lfs", "dataset": "dmc_reacher_easy"},
    "eval": {"policy": CHECKPOINT + "-good"},
    "viz": {"dataset": "dmc_reacher_easy"},
    "study": {"study": "reacher_cpu"},
    "record": {"task": "reach", "robot": "xarm7_sim"},
    "report": {"studies": "reacher_cpu"},
}


def command(name: str):
    return importlib.import_module(f"lfs_lerobot.cli.{name}").COMMAND


def test_every_key_of_every_subcommand_has_bad_values():
    for name in SUBCOMMANDS:
        missing = [key for key in command(name).keys if (name, key) not in BAD_IN and key not in BAD]
        assert not missing, f"lerobot {name}: no bad values written for {missing}"


def _checkpoint(folder: Path, damaged: bool) -> Path:
    folder.mkdir(parents=True)
    (folder / "config.json").write_text('{"type": "lfs"}')
    save_file({"w": torch.zeros(64)}, folder / "model.safetensors")
    if damaged:
        data = (folder / "model.safetensors").read_bytes()
        (folder / "model.safetensors").write_bytes(data[: len(data) // 2])
    return folder


def _concrete(value: str, tmp: Path) -> str:
    replacements = {
        MISSING: str(tmp / "does" / "not" / "exist"),
        A_FILE: str(tmp / "a_file.txt"),
        A_FOLDER: str(tmp / "a_folder"),
        CHECKPOINT + "-good": str(tmp / "good_checkpoint"),
        CHECKPOINT: str(tmp / "damaged_checkpoint"),
    }
    for token, path in replacements.items():
        if value.startswith(token):
            return path + value[len(token):]
    return value


CASES = [(name, key, bad) for name in SUBCOMMANDS for key in command(name).keys
         for bad in BAD_IN.get((name, key), BAD.get(key, []))]


@pytest.fixture(scope="module")
def paths(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("bad")
    (tmp / "a_file.txt").write_text("not a folder")
    (tmp / "a_folder").mkdir()
    (tmp / "a_folder.rrd").mkdir()
    _checkpoint(tmp / "good_checkpoint", damaged=False)
    _checkpoint(tmp / "damaged_checkpoint", damaged=True)
    return tmp


def tree(folder: Path) -> dict[str, tuple[int, int] | None]:
    """Every path under `folder` with its size and mtime (files) or None (folders)."""
    if not folder.exists():
        return {}
    return {p.relative_to(folder).as_posix(): (p.stat().st_size, p.stat().st_mtime_ns)
            if p.is_file() else None for p in folder.rglob("*")}


@pytest.fixture
def places(paths, tmp_path, monkeypatch) -> dict[str, Path]:
    """Where a command could write: the cases' files, the working directory (runs/, docs/results/ are
    relative to it), $HF_LEROBOT_HOME (datasets, caches) and the home LeRobot read at import."""
    from lerobot.utils.constants import HF_LEROBOT_HOME

    cwd, home = tmp_path / "cwd", tmp_path / "home"
    cwd.mkdir()
    home.mkdir()
    monkeypatch.chdir(cwd)
    monkeypatch.setenv("HF_LEROBOT_HOME", str(home))
    return {"cases": paths, "cwd": cwd, "home": home, "lerobot_home": Path(HF_LEROBOT_HOME)}


@pytest.mark.parametrize(("name", "key", "bad"), CASES, ids=[f"{n}-{k}={b}" for n, k, b in CASES])
def test_a_bad_value_is_one_line_naming_the_key_with_exit_code_2(name, key, bad, paths, places, capsys):
    base = {k: _concrete(v, paths) for k, v in BASE[name].items() if k != key}
    value = _concrete(bad, paths)
    before = {place: tree(folder) for place, folder in places.items()}
    code = main([name, *(f"{k}={v}" for k, v in base.items()), f"{key}={value}"])
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code == 2, (out, err)
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    # about this key and value first, not another key holding it (`episode` in `episode_length=`) nor
    # a base key the command checked before it
    assert lines[0].startswith(f"error: {key}={value}: "), lines[0]
    assert "Traceback" not in err and len(lines[0]) < 600
    assert out == ""  # nothing started (no "Equivalent LeRobot command", no collection)
    assert {place: tree(folder) for place, folder in places.items()} == before  # nothing written
    assert not any(places["cwd"].iterdir()) and not any(places["home"].iterdir())
