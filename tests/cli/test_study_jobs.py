"""`lerobot study launcher=local_jobs`: the same tiny study run one run after another in this process and
as submitit jobs on this machine, two at once, ends with the same records; a run whose lock is held is
not submitted."""

from __future__ import annotations

import json
import shutil

import pytest
import yaml
from filelock import FileLock
from support import study_presets_in

from lfs_lerobot.cli import launch, main
from lfs_lerobot.hashing import sha256_file

pytestmark = pytest.mark.slow
pytest.importorskip("submitit")

TINY_STUDY = {  # lfs (no augmentation) and no loader workers: training is deterministic on the CPU
    "description": "tiny study", "dataset": "dmc_reacher_easy",
    "collect": {"episodes": 2, "image_size": 32, "episode_length": 12, "render_quality": "fast"},
    "train": {"epochs": 1, "eval_every_epochs": 1, "eval_episodes": 1, "batch_size": 8, "num_workers": 0},
    "policies": ["lfs"], "seeds": [1, 2],
}


def evaluations(folder):
    """Per run: its evaluations (steps, returns, successes), its top-3 mean and the sha256 of every
    checkpoint's weights (the checkpoint hash in protocol.json covers train_config.json too, which
    names the run's folder)."""
    records = {}
    for run in sorted(p for p in folder.glob("lfs-seed*") if p.is_dir()):
        summary = json.loads((run / "protocol.json").read_text())
        weights = [sha256_file(run / "checkpoints" / f"{e['step']:06d}" / "pretrained_model"
                               / "model.safetensors") for e in summary["evaluations"]]
        records[run.name] = ([{k: v for k, v in e.items() if k != "checkpoint_sha256"}
                              for e in summary["evaluations"]], summary["top_k_mean"], weights)
    return records


def test_local_jobs_end_with_the_records_of_the_sequential_loop(tmp_path, monkeypatch, capsys):
    studies = study_presets_in(tmp_path / "studies", monkeypatch)
    (studies / "tiny.yaml").write_text(yaml.safe_dump(TINY_STUDY))
    common = ["study", "study=tiny", f"root={tmp_path / 'data'}", "device=cpu"]

    sequential, jobs = tmp_path / "sequential", tmp_path / "jobs"
    assert main([*common, f"output_dir={sequential}"]) == 0
    capsys.readouterr()
    assert main([*common, f"output_dir={jobs}", "launcher=local_jobs", "max_jobs=2"]) == 0
    printed = capsys.readouterr().out
    assert printed.count("started, local job") == 2  # both at once (max_jobs=2)
    expected = evaluations(sequential)
    assert sorted(expected) == ["lfs-seed1", "lfs-seed2"] and evaluations(jobs) == expected
    ran, loop = (json.loads((f / "study.json").read_text()) for f in (jobs, sequential))
    assert [[r["top_k_mean"] for r in runs] for runs in ran["results"].values()] == \
        [[r["top_k_mean"] for r in runs] for runs in loop["results"].values()]
    assert not list(jobs.glob("*.job.json"))  # each job cleared its marker
    assert "settings" in json.loads((jobs / "lfs-seed1" / "protocol.json").read_text())

    # Submitted again: every run is finished, so no job starts and the records stay.
    job_folders = sorted((jobs / "jobs").iterdir())
    assert main([*common, f"output_dir={jobs}", "launcher=local_jobs"]) == 0
    assert "started, local job" not in capsys.readouterr().out
    assert sorted((jobs / "jobs").iterdir()) == job_folders and evaluations(jobs) == expected

    # A run whose lock is held (it trains elsewhere) is skipped, the finished one reused: no job at all.
    held = tmp_path / "held"
    held.mkdir()
    shutil.copytree(jobs / "lfs-seed2", held / "lfs-seed2")
    with FileLock(str(launch.lock_path(held / "lfs-seed1"))):
        assert main([*common, f"output_dir={held}", "launcher=local_jobs"]) == 0
    printed = capsys.readouterr().out
    assert "lfs-seed1: skipped, training in another process" in printed
    assert "1 of 2 runs are not finished (lfs-seed1)" in printed and "lerobot report" in printed
    assert not (held / "lfs-seed1").exists() and not (held / "jobs").exists()
    assert not (held / "study.json").exists()
