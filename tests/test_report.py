"""The Table 2 report from fabricated studies, against figures computed here by hand."""

from __future__ import annotations

import json
import math

import matplotlib.image
import pytest

from lfs_lerobot.cli import main
from lfs_lerobot.presets import load_preset
from lfs_lerobot.protocol import FIRST_EVAL_SEED
from lfs_lerobot.report import write_report

T_975_DF2 = 4.302652729911275  # Student's t, 97.5% quantile, 2 degrees of freedom (tables)


def run(top_k_mean: float, metric: str, curve: list[float], wall_s: float = 600.0) -> dict:
    evaluations = [{"step": 10 * (i + 1), "epoch": 2.0 * (i + 1), "episodes": 10, "return": 0.0,
                    "success": 0.0, metric: v} for i, v in enumerate(curve)]
    return {"metric": metric, "top_k": 3, "top_k_mean": top_k_mean, "evaluations": evaluations,
            "wall_s": wall_s}


def study(dataset: str, metric: str, lfs: list[float], aug: list[float], oracle: float | None,
          walls: list[float] | None = None) -> dict:
    walls = walls or [600.0] * (len(lfs) + len(aug))
    return {"study": {"dataset": dataset, "description": dataset},
            "results": {"lfs": [run(v, metric, [v / 2, v, v], w)
                                for v, w in zip(lfs, walls[:len(lfs)], strict=True)],
                        "lfs_aug": [run(v, metric, [v / 2, v, v], w)
                                    for v, w in zip(aug, walls[len(lfs):], strict=True)]},
            "oracle": None if oracle is None else {metric: oracle, "episodes": 10}}


def t_interval(values: list[float]) -> tuple[float, float, float]:
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    half = T_975_DF2 * sd / math.sqrt(n)
    return mean, mean - half, mean + half


def welch(a: list[float], b: list[float]) -> tuple[float, float, float]:
    from scipy.stats import t

    ma, mb = sum(a) / len(a), sum(b) / len(b)
    va = sum((x - ma) ** 2 for x in a) / (len(a) - 1) / len(a)
    vb = sum((x - mb) ** 2 for x in b) / (len(b) - 1) / len(b)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))  # Welch-Satterthwaite
    half = t.ppf(0.975, df) * math.sqrt(va + vb)
    return ma - mb, ma - mb - half, ma - mb + half


# One interrupted, resumed run (3600 s) among 900 s runs: the median says what a run costs.
REACHER = study("dmc_reacher_easy", "return", lfs=[200.0, 260.0, 230.0], aug=[600.0, 650.0, 700.0],
                oracle=980.0, walls=[3600.0, 900.0, 900.0, 900.0, 900.0, 900.0])
PEN = study("adroit_pen", "success", lfs=[0.2, 0.3, 0.1], aug=[0.6, 0.7, 0.8], oracle=0.75)


def cell(interval: tuple[float, float, float]) -> str:
    return f"{interval[0]:.1f} [{interval[1]:.1f}, {interval[2]:.1f}]"


def test_table_intervals_difference_oracle_and_paper_figures(tmp_path):
    path = write_report([REACHER, PEN], tmp_path, "t2", "lerobot report studies=x", "84 px, 3 seeds")
    text = path.read_text()
    assert text.splitlines()[0] == "Produced by `lerobot report studies=x`"
    rows = {line.split(" | ")[0].strip("| "): line for line in text.splitlines() if line.startswith("| ")}
    reacher, pen = rows["dmc_reacher_easy"], rows["adroit_pen"]
    assert cell(t_interval([200.0, 260.0, 230.0])) in reacher
    assert cell(t_interval([600.0, 650.0, 700.0])) in reacher
    assert cell(welch([600.0, 650.0, 700.0], [200.0, 260.0, 230.0])) in reacher
    assert "| 980.0 |" in reacher and "| 261.3 | 657.4 |" in reacher  # oracle; the paper's Table 2
    assert reacher.endswith("| 3/3 | 15 min |")  # the median run, not the mean (22.5 min)
    # recorded: 8100 s + 3600 s = 3.25 h; at the medians: 6 x 900 s + 6 x 600 s = 2.5 h
    assert "(their recorded `wall_s`, dataset collection not included): 3.2 h" in text
    assert ("At each task's median run: 2.5 h (dmc_reacher_easy: 6 x 15 min; adroit_pen: 6 x 10 min)."
            in text)
    assert cell(t_interval([20.0, 30.0, 10.0])) in pen  # success rates in percent
    assert cell(welch([60.0, 70.0, 80.0], [20.0, 30.0, 10.0])) in pen
    assert "| 75.0 |" in pen and "| 22.0 | 74.8 |" in pen and "| 10 min |" in pen
    assert "Welch" in text and "scipy.stats" in text  # the method is named under the table
    for png in ("t2_curves.png", "t2_bars.png"):
        image = matplotlib.image.imread(tmp_path / png)
        assert image.shape[0] > 100 and image.shape[1] > 300 and image.std() > 0  # drawn, not blank


def study_folder(path, record: dict, preset: str | None = None):
    """A study folder holding `record` as study.json, run as study `preset` (its settings) if given."""
    path.mkdir()
    ran = record if preset is None else {**record, "study": load_preset("study", preset)}
    (path / "study.json").write_text(json.dumps(ran))
    return path


def test_report_command_rebuilds_from_study_folders(tmp_path, capsys):
    folders = [study_folder(tmp_path / "study-reacher", REACHER, "table2_reacher"),
               study_folder(tmp_path / "study-pen", PEN, "table2_pen")]
    code = main(["report", "studies=table2_reacher,table2_pen", f"study_dirs={folders[0]},{folders[1]}",
                 "name=table", f"output_dir={tmp_path / 'out'}"])
    assert code == 0
    assert (tmp_path / "out" / "table.md").read_text().startswith("Produced by `lerobot report studies=")
    (tmp_path / "unfinished").mkdir()  # a study folder without study.json
    code = main(["report", "studies=reacher_cpu", f"study_dirs={tmp_path / 'unfinished'}"])
    assert code == 2
    assert "No finished run of study reacher_cpu" in capsys.readouterr().err


@pytest.mark.parametrize(("preset", "ran", "differs"), [
    ("table2_reacher", "table2_pen", "its dataset is 'adroit_pen', the preset's is 'dmc_reacher_easy'"),
    ("reacher_cpu", "table2_reacher", "its collect is {'episodes': 100, 'image_size': 84, 'render_quality': "
                                      "'fast'}, the preset's is {'episodes': 20, 'image_size': 84}")])
def test_a_study_json_of_another_preset_is_refused(preset, ran, differs, tmp_path, capsys):
    """reacher_cpu and table2_reacher share the task, the policies and the seeds: the data and training
    settings still tell the records apart."""
    folder = study_folder(tmp_path / "study", REACHER, ran)
    args = ["report", f"studies={preset}", f"study_dirs={folder}", f"output_dir={tmp_path / 'out'}"]
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2 and f"{folder / 'study.json'} is not a record of study {preset}: {differs}" in err
    assert not (tmp_path / "out").exists()
    edited = {**load_preset("study", preset), "description": "reworded", "scale": "reworded"}
    (folder / "study.json").write_text(json.dumps({**REACHER, "study": edited}))  # the prose may change
    assert main(args) == 0


POINT = "| 5.0 [5.0, 5.0] | 5.0 [5.0, 5.0] | 0.0 [0.0, 0.0] |"


@pytest.mark.parametrize(("values", "shown"), [([5.0], "| 5.0 | 5.0 | 0.0 |"), ([5.0, 5.0], POINT)])
def test_degenerate_seed_counts_still_report(values, shown, tmp_path):
    """One seed: no interval; seeds that agree exactly: a point interval (no NaN from SciPy)."""
    one = study("dmc_reacher_easy", "return", lfs=values, aug=values, oracle=None)
    assert shown in write_report([one], tmp_path, "x", "cmd", "tiny").read_text()


def test_an_unfinished_study_reports_the_runs_finished_so_far(tmp_path, capsys):
    """No study.json yet: the report is built from the runs' own protocol.json files, labelled unfinished."""
    folder = tmp_path / "study-reacher"
    for policy, seed, top in (("lfs", 1, 200.0), ("lfs_aug", 1, 600.0), ("lfs", 2, 260.0)):
        (folder / f"{policy}-seed{seed}").mkdir(parents=True)
        (folder / f"{policy}-seed{seed}" / "protocol.json").write_text(
            json.dumps(run(top, "return", [top / 2, top, top])))
    (folder / "lfs_aug-seed2").mkdir()  # started, not finished: no protocol.json
    (folder / "oracle.json").write_text(json.dumps(
        {"return": 980.0, "success": 1.0, "episodes": 5, "first_seed": FIRST_EVAL_SEED}))  # reacher_cpu: 5
    code = main(["report", "studies=reacher_cpu", f"study_dirs={folder}", "name=partial",
                 f"output_dir={tmp_path / 'out'}"])
    assert code == 0
    text = (tmp_path / "out" / "partial.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| dmc_reacher_easy"))
    assert cell(t_interval_n([200.0, 260.0])) in row and "| 600.0 |" in row and "| 2/1 |" in row
    assert "| 980.0 |" in row
    assert "unfinished: 3 of 6 runs so far" in text  # reacher_cpu: lfs, lfs_aug x seeds 1, 2, 3


def t_interval_n(values: list[float]) -> tuple[float, float, float]:
    from scipy.stats import t

    n = len(values)
    mean = sum(values) / n
    half = t.ppf(0.975, n - 1) * math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) / math.sqrt(n)
    return mean, mean - half, mean + half


def test_the_report_goes_under_runs_and_reads_committed_records_in_place(tmp_path, monkeypatch, capsys):
    """A fresh clone: no runs/study-<preset>, the committed records read where they are, the report written
    under runs/reports/; output_dir=docs/results rewrites the committed report; runs/ wins when it exists."""
    monkeypatch.chdir(tmp_path)
    committed = tmp_path / "docs" / "results" / "runs" / "study-reacher_cpu"
    committed.mkdir(parents=True)
    preset = load_preset("study", "reacher_cpu")  # its settings: the record is the preset's
    (committed / "study.json").write_text(json.dumps({**REACHER, "study": preset}))
    assert main(["report", "studies=reacher_cpu"]) == 0
    out = capsys.readouterr().out
    assert "reading the committed records in docs/results/runs/study-reacher_cpu" in out
    written = (tmp_path / "runs" / "reports" / "table2_cpu.md").read_text()
    assert cell(t_interval([600.0, 650.0, 700.0])) in written
    assert not (tmp_path / "docs" / "results" / "table2_cpu.md").exists()
    assert main(["report", "studies=reacher_cpu", "output_dir=docs/results"]) == 0
    rewritten = (tmp_path / "docs" / "results" / "table2_cpu.md").read_text().splitlines()
    assert rewritten[1:] == written.splitlines()[1:]  # the same report; its first line, the command
    local = tmp_path / "runs" / "study-reacher_cpu"
    local.mkdir()
    other = study("dmc_reacher_easy", "return", lfs=[1.0, 2.0, 3.0], aug=[10.0, 20.0, 30.0], oracle=None)
    (local / "study.json").write_text(json.dumps({**other, "study": preset}))
    capsys.readouterr()
    assert main(["report", "studies=reacher_cpu"]) == 0
    assert "committed" not in capsys.readouterr().out
    report = (tmp_path / "runs" / "reports" / "table2_cpu.md").read_text()
    assert cell(t_interval([10.0, 20.0, 30.0])) in report


def with_losses(record: dict, losses: list[float]) -> dict:
    """`record` with every run's evaluations carrying `losses` as their train_loss."""
    results = {policy: [{**r, "evaluations": [{**e, "train_loss": v} for e, v in
                                              zip(r["evaluations"], losses, strict=True)]} for r in runs]
               for policy, runs in record["results"].items()}
    return {**record, "results": results}


def test_the_curves_get_a_row_of_training_loss_panels_where_the_records_hold_it(tmp_path):
    from lfs_lerobot.report import task_rows

    losses = [0.4, 0.1, 0.025]
    row = task_rows(with_losses(REACHER, losses))
    assert row["policies"]["lfs_aug"]["losses"] == [[(2.0, 0.4), (4.0, 0.1), (6.0, 0.025)]] * 3
    assert task_rows(REACHER)["policies"]["lfs"]["losses"] == [[], [], []]  # older records: none
    old = tmp_path / "old"
    new = tmp_path / "new"
    write_report([REACHER, PEN], old.mkdir() or old, "t2", "lerobot report studies=x", "84 px")
    write_report([with_losses(REACHER, losses), PEN], new.mkdir() or new, "t2", "lerobot report studies=x",
                 "84 px")
    before, after = (matplotlib.image.imread(d / "t2_curves.png") for d in (old, new))
    # 3.2 inches a row of panels at 80 dpi: one row without losses, two with them
    assert before.shape[0] == 256 and after.shape[0] == 512 and before.shape[1] == after.shape[1]
    width = after.shape[1]
    loss_panel = after[280:490, 40:width // 2 - 20]  # reacher's loss panel: lines drawn, not blank
    assert loss_panel.std() > 0.05


def at_scale(record: dict, epochs: int, image_size: int, precision: str | None = None) -> dict:
    """`record` as run at `epochs` and `image_size` (and `precision`), its curve stretched over them."""
    train = {"epochs": epochs, **({"precision": precision} if precision else {})}
    results = {policy: [{**r, "evaluations": [{**e, "epoch": epochs * (i + 1) / len(r["evaluations"])}
                                              for i, e in enumerate(r["evaluations"])]} for r in runs]
               for policy, runs in record["results"].items()}
    return {**record, "results": results,
            "study": {**record["study"], "train": train, "collect": {"image_size": image_size}}}


def test_a_task_at_two_scales_gets_a_row_each_their_differences_and_an_epochs_figure(tmp_path):
    longer = study("dmc_reacher_easy", "return", lfs=[300.0, 320.0, 340.0], aug=[800.0, 820.0, 900.0],
                   oracle=980.0)
    studies = [at_scale(REACHER, 6, 84), at_scale(PEN, 30, 84), at_scale(longer, 30, 84, "bf16")]
    text = write_report(studies, tmp_path, "t2", "lerobot report studies=x", "two scales").read_text()
    table_rows = [line for line in text.splitlines() if line.startswith(("| dmc_", "| adroit"))]
    # the task's rows together, in the order given, each labelled by its scale
    assert [r.split(" | ")[:2] for r in table_rows[:3]] == [
        ["| dmc_reacher_easy", "6 ep, 84 px"], ["| dmc_reacher_easy", "30 ep, 84 px, bf16"],
        ["| adroit_pen", "30 ep, 84 px"]]
    assert cell(t_interval([800.0, 820.0, 900.0])) in table_rows[1]
    between = [r for r in table_rows[3:] if "30 ep, 84 px, bf16 | 6 ep, 84 px" in r]
    assert len(between) == 1 and len(table_rows) == 4  # pen has one scale: no difference row
    assert cell(welch([300.0, 320.0, 340.0], [200.0, 260.0, 230.0])) in between[0]
    assert cell(welch([800.0, 820.0, 900.0], [600.0, 650.0, 700.0])) in between[0]
    assert "dmc_reacher_easy (30 ep, 84 px, bf16): 6 x 10 min" in text
    assert "![each task against epochs](t2_epochs.png)" in text
    image = matplotlib.image.imread(tmp_path / "t2_epochs.png")
    assert image.shape[1] > image.shape[0] > 100  # a panel per task (two), side by side
    reacher_panel = image[30:-30, 40:image.shape[1] // 2 - 20]
    pen_panel = image[30:-30, image.shape[1] // 2 + 40:-20]
    assert reacher_panel.std() > pen_panel.std() > 0  # four curves beside two: more drawn


def test_a_study_on_another_camera_is_its_own_row_labelled_by_the_camera(tmp_path):
    near = at_scale(PEN, 30, 84)
    far = at_scale(study("adroit_pen", "success", lfs=[0.1, 0.2, 0.3], aug=[0.5, 0.5, 0.8], oracle=0.75),
                   30, 84)
    far["study"]["train"]["camera"] = "vil_camera"
    text = write_report([near, far], tmp_path, "views", "lerobot report studies=x", "two views").read_text()
    rows = [line.split(" | ")[:2] for line in text.splitlines() if line.startswith("| adroit")]
    assert rows[:2] == [["| adroit_pen", "30 ep, 84 px"], ["| adroit_pen", "30 ep, 84 px, vil_camera"]]


def test_a_study_that_keeps_the_experts_failures_is_its_own_row_labelled_so(tmp_path):
    successes = at_scale(PEN, 30, 84)
    every = at_scale(study("adroit_pen", "success", lfs=[0.4, 0.5, 0.45], aug=[0.4, 0.4, 0.5], oracle=0.64),
                     30, 84)
    every["study"]["collect"]["keep_only_successful"] = False
    kept = at_scale(PEN, 30, 84)
    kept["study"]["collect"]["keep_only_successful"] = True  # named, but the presets' default: no label
    text = write_report([successes, every, kept], tmp_path, "demos", "lerobot report studies=x",
                        "demos").read_text()
    rows = [line.split(" | ")[:2] for line in text.splitlines() if line.startswith("| adroit")]
    assert rows[:3] == [["| adroit_pen", "30 ep, 84 px"], ["| adroit_pen", "30 ep, 84 px, all demos"],
                        ["| adroit_pen", "30 ep, 84 px"]]


def test_a_study_of_one_demos_count_is_a_table2_row_labelled_by_the_count(tmp_path):
    """demos: [10] is a row of Table 2 at 10 demonstrations (with the task's difference row), not a
    data-efficiency curve of one point."""
    hundred = at_scale(PEN, 30, 84)
    ten = at_scale(study("adroit_pen", "success", lfs=[0.2, 0.3, 0.25], aug=[0.4, 0.5, 0.45], oracle=0.64),
                   300, 84)
    ten["study"]["demos"] = [10]
    for r in (*ten["results"]["lfs"], *ten["results"]["lfs_aug"]):
        r["demos"] = 10
    text = write_report([hundred, ten], tmp_path, "few", "lerobot report studies=x", "few").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| adroit")]
    assert [r.split(" | ")[:2] for r in rows[:2]] == [["| adroit_pen", "30 ep, 84 px"],
                                                      ["| adroit_pen", "300 ep, 84 px, 10 demos"]]
    assert cell(welch([40.0, 50.0, 45.0], [20.0, 30.0, 25.0])) in rows[1]  # lfs_aug - lfs, in points
    assert any("300 ep, 84 px, 10 demos | 30 ep, 84 px" in r for r in rows[2:])


def test_the_report_names_the_simulator_and_flags_rows_made_under_different_ones(tmp_path):
    def under(record: dict, mujoco: str, dm_control: str) -> dict:
        versions = {"mujoco": mujoco, "dm_control": dm_control, "torch": "2.11.0"}
        return {**record, "results": {p: [{**r, "provenance": {"versions": versions}} for r in runs]
                                      for p, runs in record["results"].items()}}

    near = under(at_scale(PEN, 30, 84), "4.1.0", "1.0.53")
    same = write_report([near, under(at_scale(PEN, 30, 256), "4.1.0", "1.0.53")], tmp_path, "same", "c", "s")
    assert "Simulator of every run: mujoco 4.1.0, dm_control 1.0.53." in same.read_text()
    far = under(at_scale(PEN, 30, 84), "4.2.0", "1.0.54")
    far["study"]["train"]["camera"] = "vil_camera"
    text = write_report([near, far], tmp_path, "mixed", "c", "s").read_text()
    line = next(line for line in text.splitlines() if line.startswith("Simulator versions differ"))
    assert line.endswith("adroit_pen (30 ep, 84 px): mujoco 4.1.0, dm_control 1.0.53; "
                         "adroit_pen (30 ep, 84 px, vil_camera): mujoco 4.2.0, dm_control 1.0.54.")
