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
    "collect": {"episodes": 2, "image_size": 32, "episode_length": 12, "render_quality": "fast"},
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


RESUMABLE_STUDY = {
    "description": "resumable study", "dataset": "dmc_reacher_easy",
    "collect": {"episodes": 2, "image_size": 32, "episode_length": 12, "render_quality": "fast"},
    # 24 frames, batch 4: 6 steps an epoch; a checkpoint (and an evaluation) every 20 epochs, at 120
    # and 240: the run is killed after the first and continues from it.
    "train": {"steps": 240, "eval_every_epochs": 20, "eval_episodes": 1, "batch_size": 4, "num_workers": 0},
    "policies": ["lfs"], "seeds": [1],
}
KILLABLE = """
import sys
from pathlib import Path
from lfs_lerobot import lerobot_scripts, presets
shipped = presets.preset_dir
presets.preset_dir = lambda kind: Path(sys.argv[1]) if kind == "study" else shipped(kind)
script_path = lerobot_scripts.script_path
lerobot_scripts.script_path = lambda name: sys.argv[2] if name == "lerobot-train" else script_path(name)
from lfs_lerobot.cli import main
sys.exit(main(sys.argv[3:]))
"""
# LeRobot's lerobot-train, stopped once the checkpoint at `step` is saved and linked as last: the
# study is killed there, not after polling for it (the run could have trained on past a later one).
TRAIN_THEN_STOP = """#!{python}
import sys, threading
from pathlib import Path
from lerobot.scripts import lerobot_train
update = lerobot_train.update_last_checkpoint
def update_last_checkpoint(checkpoint_dir):
    update(checkpoint_dir)
    if Path(checkpoint_dir).name == "{step:06d}":
        Path({marker!r}).touch()
        threading.Event().wait()  # until killed
lerobot_train.update_last_checkpoint = update_last_checkpoint
sys.argv[0] = "lerobot-train"
sys.exit(lerobot_train.main())
"""


def test_an_interrupted_run_continues_from_its_last_checkpoint(tmp_path, monkeypatch, capfd):
    import os
    import signal
    import subprocess
    import sys
    import time

    studies = tmp_path / "studies"
    studies.mkdir()
    (studies / "resumable.yaml").write_text(yaml.safe_dump(RESUMABLE_STUDY))
    out = tmp_path / "study"
    args = ["study", "study=resumable", f"output_dir={out}", f"root={tmp_path / 'data'}", "device=cpu"]
    run_dir = out / "lfs-seed1"
    first = run_dir / "checkpoints" / "000120"
    stopped = tmp_path / "stopped-at-120"
    train_then_stop = tmp_path / "lerobot-train"
    train_then_stop.write_text(TRAIN_THEN_STOP.format(python=sys.executable, step=120, marker=str(stopped)))
    train_then_stop.chmod(0o755)
    process = subprocess.Popen([sys.executable, "-c", KILLABLE, str(studies), str(train_then_stop), *args],
                               start_new_session=True)
    deadline = time.monotonic() + 1800  # bounds a hang only: the run stops itself at step 120
    while not stopped.exists():
        assert process.poll() is None, "the run ended before it could be killed"
        assert time.monotonic() < deadline, "the run did not reach its checkpoint at step 120 in 30 min"
        time.sleep(0.05)
    assert (run_dir / "checkpoints" / "last").resolve().name == "000120"  # saved, then linked as last
    os.killpg(process.pid, signal.SIGKILL)  # the study and its lerobot-train, mid-run
    process.wait()
    assert not (run_dir / "checkpoints" / "000240").exists() and not (run_dir / "protocol.json").exists()
    kept = {p: p.stat().st_mtime_ns for p in first.rglob("*") if p.is_file()}

    shipped = presets.preset_dir
    monkeypatch.setattr(presets, "preset_dir", lambda kind: studies if kind == "study" else shipped(kind))
    capfd.readouterr()
    assert main(args) == 0
    printed = capfd.readouterr().out
    assert "--resume=true" in printed and f"--config_path={run_dir}/checkpoints/last" in printed
    assert {p: p.stat().st_mtime_ns for p in kept} == kept  # the first checkpoint was not trained again
    state = run_dir / "checkpoints" / "000240" / "training_state"
    assert json.loads((state / "training_step.json").read_text())["step"] == 240
    summary = json.loads((run_dir / "protocol.json").read_text())
    assert [e["step"] for e in summary["evaluations"]] == [120, 240] and summary["resumed"] is True
    assert summary["wall_s"] > 0 and not (out / "lfs-seed1.attempts.json").exists()
