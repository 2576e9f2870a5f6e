"""A robustness and data-efficiency study at a tiny scale, through the real collect / lerobot-train /
LeRobot evaluation path, and `lerobot eval distraction=` through lerobot-eval itself."""

import json
import subprocess
import sys

import pytest
import yaml
from support import expected_fingerprint

from lfs_lerobot import presets
from lfs_lerobot.cli import main

pytestmark = pytest.mark.slow

TINY = {
    "description": "tiny robustness and data efficiency", "dataset": "dmc_reacher_easy",
    "collect": {"image_size": 32, "episode_length": 12, "render_quality": "fast"},
    "train": {"epochs": 1, "eval_every_epochs": 1, "eval_episodes": 1, "batch_size": 8, "num_workers": 0},
    "policies": ["lfs_aug"], "seeds": [1], "demos": [1, 2], "eval_domains": ["none", "color_hard", "video"],
}


def with_tiny_preset(patch: pytest.MonkeyPatch, folder) -> None:
    """`study=tiny` found like the shipped presets (a real preset file in a folder of study presets)."""
    shipped = presets.preset_dir
    patch.setattr(presets, "preset_dir", lambda kind: folder if kind == "study" else shipped(kind))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("study")
    (tmp / "studies").mkdir()
    (tmp / "studies" / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    with pytest.MonkeyPatch.context() as patch:
        with_tiny_preset(patch, tmp / "studies")
        args = ["study", "study=tiny", f"output_dir={tmp / 'out'}", f"root={tmp / 'data'}", "device=cpu"]
        assert main(args) == 0
        yield tmp, args


def test_each_run_is_evaluated_in_every_test_domain_on_its_demonstrations(study, capsys):
    tmp, args = study
    written = json.loads((tmp / "out" / "study.json").read_text())
    runs = written["results"]["lfs_aug"]
    assert [r["demos"] for r in runs] == [1, 2]
    assert runs[0]["evaluations"][-1]["step"] == runs[1]["evaluations"][-1]["step"]  # same optimizer steps
    for run, demos in zip(runs, (1, 2), strict=True):
        data = tmp / f"data-{demos}demos"  # a dataset of that many demonstrations
        assert len(json.loads((data / "meta" / "lfs_lerobot.json").read_text())["episodes"]) == demos
        assert run["provenance"]["dataset_fingerprint"] == expected_fingerprint(data)
        assert run["provenance"]["distraction"] == "none"
        run_dir = tmp / "out" / f"lfs_aug-{demos}demos-seed1"
        chosen = max(run["evaluations"], key=lambda e: e["return"])
        for domain in ("color_hard", "video"):
            result = run["domains"][domain]
            assert result["provenance"]["distraction"] == domain
            assert result["provenance"]["eval_seeds"] == [1000]
            assert [e["step"] for e in result["evaluations"]] == [chosen["step"]]  # the clean selection
            assert result["evaluations"][0]["checkpoint_sha256"] == chosen["checkpoint_sha256"]
            evaluated = run_dir / f"protocol_{domain}" / f"step_{chosen['step']:06d}"
            info = json.loads((evaluated / "eval_info.json").read_text())
            assert result["top_k_mean"] == info["overall"]["avg_sum_reward"]
            assert [e["seed"] for e in info["per_episode"]] == [1000]
            assert json.loads((run_dir / f"domain_{domain}.json").read_text()) == result
    assert "| lfs_aug, 2 demos |" in (tmp / "out" / "study.md").read_text()
    # A second run reuses every finished run and test-domain evaluation.
    stamps = {p: p.stat().st_mtime_ns for p in (tmp / "out").rglob("*.json") if p.name != "study.json"}
    capsys.readouterr()
    with pytest.MonkeyPatch.context() as patch:
        with_tiny_preset(patch, tmp / "studies")
        assert main(args) == 0
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert "lerobot-train" not in capsys.readouterr().out


def test_lerobot_eval_runs_lerobot_eval_in_a_test_domain(study, capsys):
    tmp, _ = study
    run_dir = tmp / "out" / "lfs_aug-2demos-seed1"
    assert main(["eval", f"policy={run_dir}", "episodes=1", "distraction=video", "device=cpu"]) == 0
    printed = capsys.readouterr().out
    assert "--env.distraction=video" in printed and "in test domain video" in printed
    out = run_dir / "eval_1ep_video"
    assert json.loads((out / "eval_info.json").read_text())["overall"]["n_episodes"] == 1
    record = json.loads((out / "provenance.json").read_text())
    assert record["distraction"] == "video" and record["eval_seeds"] == [1000]


def test_each_run_is_evaluated_again_on_its_own_seeds_as_lerobot_eval_gives(study, tmp_path, capsys):
    """`analysis.own_seeds`: every checkpoint of each run on the seeds its training seed gives (3000.. for
    seed 1), each figure what `lerobot eval seed=` returns for that checkpoint; read back on a second call."""
    from lfs_lerobot.analysis import own_seeds

    tmp, _ = study
    report = tmp_path / "reports" / "own.md"
    argv = [f"study_dir={tmp / 'out'}", f"output={report}", "device=cpu"]
    done = subprocess.run([sys.executable, "-m", "lfs_lerobot.analysis.own_seeds", *argv],
                          capture_output=True, text=True, timeout=600)  # as a user runs it
    assert done.returncode == 0, done.stderr[-2000:]
    for demos in (1, 2):
        run_dir = tmp / "out" / f"lfs_aug-{demos}demos-seed1"
        mine = json.loads((run_dir / "own_seeds.json").read_text())
        assert mine["provenance"]["eval_seeds"] == [3000]
        clean = json.loads((run_dir / "protocol.json").read_text())
        assert [e["step"] for e in mine["evaluations"]] == [e["step"] for e in clean["evaluations"]]
        step = mine["evaluations"][-1]["step"]
        evaluated = run_dir / "protocol_own_seeds" / f"step_{step:06d}"
        info = json.loads((evaluated / "eval_info.json").read_text())
        assert [e["seed"] for e in info["per_episode"]] == [3000]
        model = run_dir / "checkpoints" / f"{step:06d}" / "pretrained_model"
        out = tmp_path / f"eval-{demos}"
        args = ["eval", f"policy={model}", "episodes=1", "seed=3000", f"output_dir={out}", "device=cpu"]
        assert main(args) == 0
        independent = json.loads((out / "eval_info.json").read_text())["overall"]["avg_sum_reward"]
        assert mine["evaluations"][-1]["return"] == pytest.approx(independent, rel=1e-6)
    text = report.read_text()
    assert text.startswith(f"Produced by `python -m lfs_lerobot.analysis.own_seeds {' '.join(argv)}`")
    assert "| lfs_aug-2demos | 1 |" in text
    stamps = {p: p.stat().st_mtime_ns for p in (tmp / "out").rglob("own_seeds.json")}
    assert own_seeds.main(argv) == 0
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert own_seeds.main([f"study_dir={tmp / 'missing'}"]) == 2
    assert "no such folder" in capsys.readouterr().err
