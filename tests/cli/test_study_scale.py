"""`lerobot study`'s scale on the command line (seeds=, epochs=, image_size=, precision=), the reuse check
that keeps runs of other settings out of a study, the paper-scale presets, and the launcher's bookkeeping
(locks, job markers, the SLURM submission through fake SLURM commands): nothing here trains."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from support import skip_or_fail_under_ci

from lfs_lerobot.cli import launch, main
from lfs_lerobot.cli.report import check_record_of
from lfs_lerobot.cli.study import (
    Overrides,
    RunSpec,
    check_reuse,
    datasets_of,
    default_output_dir,
    execute,
    plan_runs,
    settings_conflict,
)
from lfs_lerobot.presets import PresetError, load_preset, preset_names

RECORDS = Path(__file__).resolve().parents[2] / "docs" / "results" / "runs"
PAPER = {"adroit_pen": (100, 25), "adroit_relocate": (100, 25), "dmc_reacher_easy": (100, 10),
         "dmc_walker_stand": (100, 10), "dmc_walker_walk": (100, 10), "dmc_finger_spin": (100, 10),
         "dmc_cheetah_run": (100, 10), "xarm_reach": (10, 20), "xarm_pick": (20, 20)}


def test_a_paper_scale_preset_for_every_table2_row():
    assert sorted(n for n in preset_names("study") if n.startswith("table2_paper_")) == \
        sorted(f"table2_paper_{row}" for row in PAPER)
    for row, (demos, episodes) in PAPER.items():
        study = load_preset("study", f"table2_paper_{row}")
        data = study.get("record") or study["collect"]
        assert study["dataset"] == row and study["seeds"] == [1, 2, 3, 4, 5]
        assert data["episodes"] == demos and data["image_size"] == 256 and "render_quality" not in data
        assert ("record" in study) == row.startswith("xarm")
        train = study["train"]
        assert (train["epochs"], train["eval_every_epochs"], train["eval_episodes"]) == (100, 2, episodes)


def test_overrides_set_the_seeds_epochs_and_image_size_and_name_the_folder():
    preset = load_preset("study", "table2_reacher")
    values = {"seeds": "4,1", "epochs": "30", "image_size": "128"}
    study = Overrides.of(values).apply(preset)
    assert study["seeds"] == [4, 1] and study["train"]["epochs"] == 30
    assert study["collect"]["image_size"] == 128
    assert preset["seeds"] == [1, 2, 3] and preset["train"]["epochs"] == 6  # the preset is untouched
    assert default_output_dir("table2_reacher", preset, Overrides.of(values)) == \
        Path("runs/study-table2_reacher-epochs30-image_size128")
    # seeds add or drop runs, the preset's own values change nothing: the preset's folder
    for same in ({"seeds": "1,2,3,4,5"}, {"epochs": "6", "image_size": "84"}, {}):
        assert default_output_dir("table2_reacher", preset, Overrides.of(same)) == \
            Path("runs/study-table2_reacher")
    xarm = Overrides.of({"image_size": "84"}).apply(load_preset("study", "table2_xarm_reach"))
    assert xarm["record"]["image_size"] == 84 and "collect" not in xarm  # recorded in the twin at 84 px
    # the dataset variant follows: the runs train on the 128 px collection
    (spec, *_) = plan_runs(study, Path("out"), datasets_of(study, {}), {}, [])
    assert spec.args["image_size"] == "128" and spec.args["epochs"] == "30" and spec.seed == 4


def test_a_precision_override_sets_every_run_and_names_the_folder_where_it_differs():
    pen = load_preset("study", "pen_256px")  # a bf16 preset, on a CPU without bf16: precision=fp32
    assert pen["train"]["precision"] == "bf16"
    fp32 = Overrides.of({"precision": "fp32"})
    assert default_output_dir("pen_256px", pen, fp32) == Path("runs/study-pen_256px-fp32")
    assert default_output_dir("pen_256px", pen, Overrides.of({"precision": "bf16"})) == \
        Path("runs/study-pen_256px")  # the preset's own precision: its folder
    specs = plan_runs(fp32.apply(pen), Path("out"), datasets_of(fp32.apply(pen), {}), {}, [])
    assert {s.args["precision"] for s in specs} == {"fp32"} and len(specs) == 2 * len(pen["seeds"])
    assert pen["train"]["precision"] == "bf16"  # the preset is untouched
    reacher = load_preset("study", "table2_reacher")  # fp32 by default (no precision key)
    assert default_output_dir("table2_reacher", reacher, fp32) == Path("runs/study-table2_reacher")
    assert default_output_dir("table2_reacher", reacher, Overrides.of({"precision": "bf16"})) == \
        Path("runs/study-table2_reacher-bf16")
    assert Overrides.read(json.loads(json.dumps(fp32.record()))) == fp32  # overrides.json
    # fp32 on an fp32 preset changes no run: its committed records (settings without precision) are reused
    walk = fp32.apply(load_preset("study", "table2_walker_walk"))
    assert "precision" not in walk["train"]
    folder = RECORDS / "study-table2_walker_walk"
    check_reuse(plan_runs(walk, folder, datasets_of(walk, {}), {}, []), folder)


def test_a_policies_override_runs_those_entries_in_the_study_folder_and_is_recorded():
    preset = load_preset("study", "table2_reacher")
    overrides = Overrides.of({"policies": "lfs_aug, timm:resnet18 random_weights=true"})
    study = overrides.apply(preset)
    assert study["policies"] == ["lfs_aug", "timm:resnet18 random_weights=true"]
    assert preset["policies"] == ["lfs", "lfs_aug"]  # the preset is untouched
    # the same runs as the preset's lfs_aug, so they share its folder (and its finished runs)
    assert default_output_dir("table2_reacher", preset, overrides) == Path("runs/study-table2_reacher")
    assert Overrides.read(json.loads(json.dumps(overrides.record()))) == overrides  # overrides.json
    specs = plan_runs(study, Path("out"), datasets_of(study, {}), {}, [])
    assert [(s.run_dir.name, s.args["policy"], s.args.get("encoder"), s.args.get("random_weights"))
            for s in specs[:2]] == [("lfs_aug-seed1", "lfs_aug", None, None),
                                    ("timm_resnet18_random_weights_true-seed1", "frozen", "timm:resnet18",
                                     "true")]
    assert len(specs) == 2 * len(preset["seeds"])


@pytest.mark.parametrize("name", ["table2_reacher", "table2_pen", "table2_xarm_reach",
                                  "data_efficiency_walker_stand", "robustness_finger_spin"])
def test_the_committed_records_are_reused_at_their_scale_and_refused_at_another(name):
    folder = RECORDS / f"study-{name}"
    study = load_preset("study", name)
    check_reuse(plan_runs(study, folder, datasets_of(study, {}), {}, []), folder)  # records without settings
    other = Overrides(epochs=50).apply(study)  # none of them ran 50 epochs
    with pytest.raises(PresetError, match=r"of its runs were trained with other settings \(lfs-"):
        check_reuse(plan_runs(other, folder, datasets_of(other, {}), {}, []), folder)


def test_a_recorded_setting_that_differs_is_named(tmp_path):
    run = tmp_path / "lfs-seed1"
    run.mkdir()
    settings = {"dataset": "dmc_reacher_easy", "epochs": "6", "image_size": "84", "policy": "lfs",
                "seed": "1"}
    (run / "protocol.json").write_text(json.dumps({"evaluations": [], "settings": settings}))
    assert settings_conflict(run, {**settings, "root": "/elsewhere", "device": "cuda", "num_workers": "0"}) \
        is None  # where and how fast it ran are not settings
    assert settings_conflict(run, {**settings, "image_size": "256"}) == "image_size=84 (now 256)"


def test_a_study_at_another_scale_in_a_used_folder_stops_before_collecting(tmp_path, capsys):
    folder = tmp_path / "study"
    shutil.copytree(RECORDS / "study-table2_reacher", folder)
    overrides = folder / "overrides.json"  # the committed study's own (its policies), left as it was
    before = overrides.read_bytes()
    code = main(["study", "study=table2_reacher", f"output_dir={folder}", "epochs=30",
                 f"root={tmp_path / 'data'}"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "trained with other settings" in err and "epochs about 6.02 (now 30)" in err
    assert not (tmp_path / "data").exists()
    assert overrides.read_bytes() == before


@pytest.mark.parametrize(("args", "start"), [
    (["wait=false"], "error: wait=false: only with launcher=slurm"),
    (["slurm_partition=gpu", "launcher=local_jobs"], "error: slurm_partition=gpu: only with launcher=slurm"),
    (["max_jobs=2"], "error: max_jobs=2: only with launcher=local_jobs or slurm"),
    (["launcher=slurm"], "error: launcher=slurm: no SLURM on this machine"),
])
def test_launcher_keys_that_do_not_fit_together(args, start, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PATH", str(tmp_path))  # no sbatch here
    assert main(["study", "study=reacher_cpu", f"output_dir={tmp_path / 'out'}", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(start) and len(err.splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_jobs_without_submitit_say_how_to_install_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "submitit", None)  # importlib.util.find_spec: not installed
    assert main(["study", "study=reacher_cpu", f"output_dir={tmp_path / 'out'}", "launcher=local_jobs"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "pip install 'lerobot_policy_lfs[cluster]'" in err, err


def test_a_run_is_busy_while_its_lock_is_held_or_its_job_lives(tmp_path):
    from filelock import FileLock

    run = tmp_path / "lfs-seed1"
    assert launch.busy(run) is None
    with FileLock(str(launch.lock_path(run))):
        assert "lock" in launch.busy(run)
    assert launch.busy(run) is None
    launch.write_marker(run, "local_jobs", str(os.getpid()), tmp_path / "jobs")  # a live process
    assert "local_jobs job" in launch.busy(run)
    ended = subprocess.Popen(["true"])
    ended.wait()
    launch.write_marker(run, "local_jobs", str(ended.pid), tmp_path / "jobs")  # its process is gone
    assert launch.busy(run) is None
    marker = json.loads(launch.marker_path(run).read_text())
    assert marker["host"] == socket.gethostname()
    launch.clear_marker(run, "another job")  # a later job's marker stays
    assert launch.marker_path(run).exists()
    launch.clear_marker(run, str(ended.pid))
    assert not launch.marker_path(run).exists()


FAKE_SBATCH = """#!/bin/sh
cp "$1" {copy}
echo "Submitted batch job 4242"
"""
FAKE_SACCT = """#!/bin/sh
printf 'JobID|State|NodeList\\n4242_0|PENDING|\\n4242_1|RUNNING|node1\\n'
"""


def test_slurm_submits_one_array_task_per_missing_run_and_skips_queued_ones(tmp_path, monkeypatch, capsys):
    pytest.importorskip("submitit")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name, text in {"sbatch": FAKE_SBATCH.format(copy=tmp_path / "sbatch.sh"), "sacct": FAKE_SACCT,
                       "srun": "#!/bin/sh\n", "scancel": "#!/bin/sh\n"}.items():
        (bin_dir / name).write_text(text)
        (bin_dir / name).chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    how = launch.launch_of({"launcher": "slurm", "slurm_partition": "gpu", "slurm_gpus_per_node": "1",
                            "slurm_cpus_per_task": "8", "slurm_time_min": "90", "max_jobs": "1",
                            "wait": "false"})
    assert not how.wait
    out = tmp_path / "study"
    specs = [RunSpec(run_dir=out / f"lfs-seed{seed}", args={"policy": "lfs", "seed": str(seed)}, policy="lfs",
                     seed=seed, device="cuda") for seed in (1, 2)]
    submitted = launch.submit(specs, how, out / "jobs", "study-tiny", execute)
    assert [job.job_id for _, job in submitted] == ["4242_0", "4242_1"]
    script = (tmp_path / "sbatch.sh").read_text()
    for line in ("--partition=gpu", "--gpus-per-node=1", "--cpus-per-task=8", "--time=90", "--array=0-1%1",
                 "--job-name=study-tiny"):
        assert f"#SBATCH {line}" in script, script
    for spec, job in submitted:
        marker = json.loads(launch.marker_path(spec.run_dir).read_text())
        assert marker["launcher"] == "slurm" and marker["job_id"] == job.job_id
    assert "submitted, SLURM job 4242_0" in capsys.readouterr().out
    # submitted again while sacct says pending / running: nothing is submitted twice
    (tmp_path / "sbatch.sh").unlink()
    assert launch.submit(specs, how, out / "jobs", "study-tiny", execute) == []
    assert not (tmp_path / "sbatch.sh").exists()
    assert capsys.readouterr().out.count("is queued or running") == 2


def test_report_reads_a_study_json_with_overrides_as_the_presets(tmp_path):
    preset = load_preset("study", "table2_reacher")
    overrides = {"seeds": [1, 2], "epochs": 30}
    record = {"study": Overrides.read(overrides).apply(preset), "overrides": overrides}
    check_record_of("table2_reacher", preset, record, tmp_path / "study.json")
    with pytest.raises(PresetError, match="is not a record of study"):  # the record without overrides
        check_record_of("table2_reacher", preset, {"study": record["study"]}, tmp_path / "study.json")


def test_cpu_has_bf16_agrees_with_the_kernels_cpu_flags():
    from lfs_lerobot.cli.train import cpu_has_bf16

    info = Path("/proc/cpuinfo")
    if not info.is_file():  # CI runs on Linux: there the flags must be read, never skipped
        skip_or_fail_under_ci("no /proc/cpuinfo (not Linux)")
    flags = set(next(line for line in info.read_text().splitlines() if line.startswith("flags")).split())
    assert cpu_has_bf16() == bool({"avx512_bf16", "amx_bf16", "amx_tile"} & flags)


@pytest.mark.parametrize(("name", "values", "native", "warned"), [
    ("pen_256px", {}, False, True),                        # a bf16 preset where bf16 is emulated
    ("pen_256px", {"output_dir": "elsewhere"}, False, True),
    ("pen_256px", {"precision": "fp32"}, False, False),    # the way out the warning names
    ("pen_256px", {}, True, False),                        # a CPU with bf16 instructions
    ("pen_256px", {"device": "cuda"}, False, False),
    ("table2_reacher", {}, False, False),                  # an fp32 preset
])
def test_a_bf16_study_on_a_cpu_that_emulates_bf16_says_how_to_train_in_fp32(name, values, native, warned,
                                                                            monkeypatch, capsys):
    from lfs_lerobot.cli import study as study_cli

    monkeypatch.setattr(study_cli.train, "cpu_has_bf16", lambda: native)  # the CPU's instruction set
    preset = load_preset("study", name)
    overrides = Overrides.of(values)
    study_cli.warn_emulated_bf16(name, preset, overrides.apply(preset), overrides, values)
    captured = capsys.readouterr()
    assert captured.out == ""
    if not warned:
        assert captured.err == ""
        return
    (line,) = captured.err.splitlines()
    assert line.startswith("warning: study pen_256px trains in bf16 on a CPU without bf16 instructions")
    folder = "" if "output_dir" in values else ", in runs/study-pen_256px-fp32"
    assert line.endswith(f"`precision=fp32` trains its runs in fp32{folder}")
