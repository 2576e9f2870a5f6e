"""`lerobot study`'s line per run, and `reuse_runs_from:`, on fabricated studies: training stands in (a
protocol.json written where `lerobot train` would write it), so nothing is collected or trained."""

import json
import re
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from support import study_presets_in

from lfs_lerobot.cli import main, study, train
from lfs_lerobot.presets import PresetError, load_preset
from lfs_lerobot.provenance import machine

TRAIN = {"epochs": 1, "eval_every_epochs": 1, "eval_episodes": 1, "batch_size": 8, "num_workers": 0}
BASE = {"dataset": "dmc_reacher_easy",
        "collect": {"image_size": 32, "episode_length": 12, "render_quality": "fast"}, "train": TRAIN}
SOURCE = {**BASE, "description": "source", "collect": {**BASE["collect"], "episodes": 4},
          "policies": ["lfs", "lfs_aug"], "seeds": [1, 2]}
DEMOS = {**BASE, "description": "demos", "policies": ["lfs", "lfs_aug"], "seeds": [1, 2], "demos": [2, 4],
         "reuse_runs_from": "source"}


def summary(top: float) -> dict:
    return {"metric": "return", "top_k": 3, "top_k_mean": top, "evaluations": [
        {"step": 1, "epoch": 1.0, "return": top, "success": 0.0, "episodes": 1}]}


@pytest.fixture
def fake(tmp_path, monkeypatch):
    """Study presets from tmp_path/studies; `lerobot train` writes a protocol.json (top-3 mean 100 x seed),
    recording each run it trains; the working directory is tmp_path (runs/, docs/results/runs/)."""
    studies = study_presets_in(tmp_path / "studies", monkeypatch)
    monkeypatch.chdir(tmp_path)
    trained = []

    def lerobot_train(args, passthrough):
        out = Path(args["output_dir"])
        out.mkdir(parents=True, exist_ok=True)
        (out / "protocol.json").write_text(json.dumps(summary(100.0 * int(args["seed"]))))
        trained.append(out.name)
        return 0

    monkeypatch.setattr(train, "run", lerobot_train)
    monkeypatch.setattr(study, "make_dataset", lambda study_, data: True)
    dataset = SimpleNamespace(root=tmp_path, metadata={"env": {}})
    monkeypatch.setattr(study, "resolve_dataset", lambda selection: dataset)
    monkeypatch.setattr(study, "dataset_record", lambda root: {})
    monkeypatch.setattr(study, "oracle_on_eval_seeds", lambda *args: None)
    monkeypatch.setattr(study, "estimated_run_s", lambda args: 600.0)

    def write(name: str, preset: dict) -> None:
        (studies / f"{name}.yaml").write_text(yaml.safe_dump(preset))

    return SimpleNamespace(write=write, trained=trained)


def test_each_run_prints_a_line_as_it_starts_and_ends_with_the_time_left(fake, capsys):
    fake.write("tiny", {**SOURCE, "description": "tiny"})
    finished = Path("runs/study-tiny/lfs-seed1")  # finished in an earlier invocation
    finished.mkdir(parents=True)
    (finished / "protocol.json").write_text(json.dumps(summary(50.0)))
    assert main(["study", "study=tiny"]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("run ")]
    assert lines[0] == "run 1/4 lfs seed 1: reused (finished earlier)"
    # nothing finished yet in this invocation: lerobot train's estimate (600 s here) x the 3 runs left
    assert lines[1] == "run 2/4 lfs_aug seed 1: started; about 30.0 min left (estimate)"
    assert re.fullmatch(r"run 2/4 lfs_aug seed 1: finished in \d+ s, top-3 mean 100\.0; about \d+ s left",
                        lines[2])
    assert lines[3] == "run 3/4 lfs seed 2: started"  # a run finished: the rest is timed by it
    assert re.fullmatch(r"run 4/4 lfs_aug seed 2: finished in \d+ s, top-3 mean 200\.0; none left", lines[6])
    assert fake.trained == ["lfs_aug-seed1", "lfs-seed2", "lfs_aug-seed2"]


def test_before_a_run_finishes_the_time_left_is_the_studys_earlier_runs_on_a_machine_like_this(fake, capsys):
    """lerobot train's rates are one machine's; runs of this study recorded on this kind of machine time
    the rest, those of another machine do not."""
    fake.write("tiny", {**SOURCE, "description": "tiny"})
    for run, wall_s, where in (("lfs-seed1", 1200.0, machine()), ("lfs-seed2", 30000.0, {"cpu": "other"})):
        Path("runs/study-tiny", run).mkdir(parents=True)
        record = {**summary(50.0), "wall_s": wall_s, "provenance": {"machine": where}}
        Path("runs/study-tiny", run, "protocol.json").write_text(json.dumps(record))
    assert main(["study", "study=tiny"]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("run ")]
    # 2 runs left x the one same-machine run's 1200 s; not the estimate (600 s), not the other machine's
    assert lines[1] == ("run 2/4 lfs_aug seed 1: started; about 40.0 min left (timed by 1 earlier run(s) of "
                        "this study on a machine like this one)")
    assert fake.trained == ["lfs_aug-seed1", "lfs_aug-seed2"]


def test_seeds_on_the_command_line_are_timed_by_the_studys_other_seeds(fake, capsys):
    """`seeds=2` runs only seed 2; seed 1's runs, finished earlier in the same folder, time it."""
    fake.write("tiny", {**SOURCE, "description": "tiny"})
    for run, wall_s in (("lfs-seed1", 600.0), ("lfs_aug-seed1", 1800.0)):
        Path("runs/study-tiny", run).mkdir(parents=True)
        record = {**summary(50.0), "wall_s": wall_s, "provenance": {"machine": machine()}}
        Path("runs/study-tiny", run, "protocol.json").write_text(json.dumps(record))
    assert main(["study", "study=tiny", "seeds=2"]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("run ")]
    # 2 runs left x the mean of seed 1's two runs (1200 s), not the estimate (600 s a run)
    assert lines[0] == ("run 1/2 lfs seed 2: started; about 40.0 min left (timed by 2 earlier run(s) of "
                        "this study on a machine like this one)")
    assert fake.trained == ["lfs-seed2", "lfs_aug-seed2"]


def test_a_study_reuses_the_runs_it_shares_with_another_and_trains_only_the_rest(fake, capsys):
    fake.write("source", SOURCE)
    fake.write("demos", DEMOS)
    source = Path("runs/study-source")
    for run in ("lfs-seed1", "lfs_aug-seed1", "lfs-seed2"):  # lfs_aug seed 2 not finished there
        (source / run).mkdir(parents=True)
        (source / run / "protocol.json").write_text(json.dumps(summary(7.0)))
    for cache in ("oracle.json", "floor.json"):
        (source / cache).write_text(json.dumps({"return": 1.0}))
    assert main(["study", "study=demos"]) == 0
    out = capsys.readouterr().out
    # the source's 4 demonstrations are this study's 4-demo runs; the 2-demo ones and the missing one train
    assert sorted(fake.trained) == ["lfs-2demos-seed1", "lfs-2demos-seed2", "lfs_aug-2demos-seed1",
                                    "lfs_aug-2demos-seed2", "lfs_aug-4demos-seed2"]
    here = Path("runs/study-demos")
    for run in ("lfs-seed1", "lfs_aug-seed1", "lfs-seed2"):
        copied = here / run.replace("-seed", "-4demos-seed")
        assert (copied / "protocol.json").read_bytes() == (source / run / "protocol.json").read_bytes()
        assert json.loads((copied / "reused.json").read_text()) == {"from": str(source / run)}
    assert (here / "oracle.json").read_bytes() == (source / "oracle.json").read_bytes()
    assert (here / "floor.json").is_file()
    assert "run 3/8 lfs 4 demos seed 1: reused from study source (runs/study-source/lfs-seed1)" in out
    written = json.loads((here / "study.json").read_text())["results"]
    assert [r["top_k_mean"] for r in written["lfs"] if r["demos"] == 4] == [7.0, 7.0]
    # again: nothing trains, the copies are read back
    fake.trained.clear()
    assert main(["study", "study=demos"]) == 0
    assert fake.trained == []
    assert "run 3/8 lfs 4 demos seed 1: reused (copied earlier from runs/study-source/lfs-seed1)" in \
        capsys.readouterr().out


def test_committed_records_are_reused_where_runs_has_none(fake):
    fake.write("source", SOURCE)
    fake.write("demos", DEMOS)
    committed = Path("docs/results/runs/study-source/lfs-seed2")
    committed.mkdir(parents=True)
    (committed / "protocol.json").write_text(json.dumps(summary(3.0)))
    demos = load_preset("study", "demos")
    assert study.reuse_source(demos, Path("elsewhere/study-demos"), "lfs", 2, 4) == committed
    assert study.reuse_source(demos, Path("elsewhere/study-demos"), "lfs", 2, 2) is None  # other data
    assert study.reuse_source(demos, Path("elsewhere/study-demos"), "lfs", 1, 4) is None  # not finished
    # an unfinished study's report reads it in place
    record = study.finished_record("demos", Path("elsewhere/study-demos"))
    assert [r["top_k_mean"] for r in record["results"]["lfs"]] == [3.0]


def test_a_test_domain_the_other_study_did_not_evaluate_runs_on_its_linked_checkpoints(fake, monkeypatch):
    fake.write("source", SOURCE)
    fake.write("domains", {**SOURCE, "description": "domains", "policies": ["lfs"], "seeds": [1, 2],
                           "eval_domains": ["none", "color_hard"], "reuse_runs_from": "source"})
    source = Path("runs/study-source")
    (source / "lfs-seed1" / "checkpoints" / "000001").mkdir(parents=True)  # trained here: checkpoints
    (source / "lfs-seed2").mkdir(parents=True)  # its record only (a committed one): cannot be evaluated
    for run in ("lfs-seed1", "lfs-seed2"):
        (source / run / "protocol.json").write_text(json.dumps(summary(7.0)))
    evaluated = []

    def in_domain(run_dir, env, domain, *args):
        checkpoints = run_dir / "checkpoints"
        evaluated.append((run_dir.name, domain, sorted(p.name for p in checkpoints.iterdir())
                          if checkpoints.exists() else []))
        return summary(1.0)

    monkeypatch.setattr(study, "evaluate_in_domain", in_domain)
    assert main(["study", "study=domains"]) == 0
    assert fake.trained == ["lfs-seed2"]
    link = Path("runs/study-domains/lfs-seed1/checkpoints")
    assert link.is_symlink() and link.resolve() == (source / "lfs-seed1" / "checkpoints").resolve()
    assert evaluated == [("lfs-seed1", "color_hard", ["000001"]), ("lfs-seed2", "color_hard", [])]


@pytest.mark.parametrize(("change", "message"), [
    ({"train": {**TRAIN, "epochs": 2}}, "trains with"),
    ({"dataset": "dmc_walker_stand"}, "trains on dmc_walker_stand"),
    ({"collect": {"image_size": 64, "episode_length": 12, "episodes": 4}}, "has collect:"),
    ({"collect": {**BASE["collect"], "episodes": 3}}, "trains on 3 demonstrations, not one of demos"),
    ({"eval_domains": ["none", "video"], "background_dir": "/clips"}, "evaluates its test domains with"),
])
def test_reuse_needs_the_same_data_and_training(fake, change, message):
    fake.write("source", {**SOURCE, **change})
    with pytest.raises(PresetError, match=message):
        study.check_study("demos", DEMOS)


def test_the_shipped_studies_that_share_runs_say_so():
    for name, source in (("data_efficiency_walker_stand", "table2_walker_stand"),
                         ("data_efficiency_finger_spin", "robustness_finger_spin"),
                         ("robustness_walker_stand", "table2_walker_stand")):
        preset = load_preset("study", name)
        assert preset["reuse_runs_from"] == source
        study.check_study(name, preset)  # the same data and training keys
    # the committed data-efficiency 100-demo records are those studies' records, byte for byte
    committed = Path(__file__).resolve().parents[2] / "docs" / "results" / "runs"
    for name, source in (("data_efficiency_walker_stand", "table2_walker_stand"),
                         ("data_efficiency_finger_spin", "robustness_finger_spin")):
        for policy in ("lfs", "lfs_aug"):
            ours = committed / f"study-{name}" / f"{policy}-100demos-seed1" / "protocol.json"
            theirs = committed / f"study-{source}" / f"{policy}-seed1" / "protocol.json"
            assert ours.read_bytes() == theirs.read_bytes()


def test_a_recorded_studys_records_report_without_its_dataset(tmp_path):
    """Data recorded in the twin or on the arm: a fresh clone's report needs no dataset for the oracle
    (the twin's demonstrator runs in the twin; an operator on the arm has none to run)."""
    run = tmp_path / "study-table2_xarm_reach" / "lfs-seed1"
    run.mkdir(parents=True)
    (run / "protocol.json").write_text(json.dumps(summary(0.5)))
    record = study.finished_record("table2_xarm_reach", run.parent)
    assert record["oracle"]["episodes"] == 20 and record["oracle"]["actor"] == "scripted, noise 0"
    assert [r["seed"] for r in record["results"]["lfs"]] == [1]
    arm = {"dataset": "xarm_reach", "record": {"robot": "xarm7", "teleop": "spacemouse"}}
    assert study.oracle_on_eval_seeds(arm, {"dataset": "xarm_reach"}, tmp_path / "arm") is None


def test_at_another_scale_the_runs_are_reused_from_the_other_study_at_that_scale(fake, capsys):
    """epochs= on the command line applies to both studies: the other study's runs of that scale (its
    own folder, runs/study-source-epochs2) are reused; the preset-scale ones are not."""
    fake.write("source", SOURCE)
    fake.write("demos", DEMOS)
    for folder, top in (("runs/study-source", 1.0), ("runs/study-source-epochs2", 9.0)):
        for run in ("lfs-seed1", "lfs_aug-seed1", "lfs-seed2", "lfs_aug-seed2"):
            (Path(folder) / run).mkdir(parents=True)
            (Path(folder) / run / "protocol.json").write_text(json.dumps(summary(top)))
    assert main(["study", "study=demos", "epochs=2"]) == 0
    assert sorted(fake.trained) == ["lfs-2demos-seed1", "lfs-2demos-seed2", "lfs_aug-2demos-seed1",
                                    "lfs_aug-2demos-seed2"]
    written = json.loads(Path("runs/study-demos-epochs2/study.json").read_text())["results"]
    assert [r["top_k_mean"] for r in written["lfs"] if r["demos"] == 4] == [9.0, 9.0]
    assert "reused from study source (runs/study-source-epochs2/lfs-seed1)" in capsys.readouterr().out
