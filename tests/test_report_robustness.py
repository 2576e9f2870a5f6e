"""The Table 3 (robustness) and data-efficiency reports from fabricated studies, against figures
computed here by hand."""

from __future__ import annotations

import json
import math

import matplotlib.image
import pytest

from lfs_lerobot.cli import main
from lfs_lerobot.envs.factory import frames_in_domains
from lfs_lerobot.presets import load_preset
from lfs_lerobot.report import write_data_efficiency_report, write_robustness_report

# Student's t, 97.5% quantiles (tables): 1, 2 and 5 degrees of freedom.
T_975 = {1: 12.706204736174694, 2: 4.302652729911275, 5: 2.570581835636314}
POLICIES = ["lfs", "lfs_aug", "lfs_jitter", "lfs_overlay"]
DOMAINS = ["none", "color_hard", "video"]


def t_interval(values: list[float]) -> tuple[float, float, float]:
    n = len(values)
    mean = sum(values) / n
    half = T_975[n - 1] * math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) / math.sqrt(n)
    return mean, mean - half, mean + half


def cell(values: list[float]) -> str:
    mean, low, high = t_interval(values)
    return f"{mean:.1f} [{low:.1f}, {high:.1f}]"


def run(clean: float, color: float, video: float, wall_s: float = 600.0, demos: int | None = None) -> dict:
    record = {"metric": "return", "top_k": 3, "top_k_mean": clean, "wall_s": wall_s,
              "evaluations": [{"step": 10, "epoch": 1.0, "episodes": 10, "return": clean, "success": 0.0}],
              "domains": {"color_hard": {"top_k_mean": color, "wall_s": 60.0},
                          "video": {"top_k_mean": video, "wall_s": 90.0}}}
    if demos is not None:
        record["demos"] = demos
        del record["domains"]
    return record


# Returns (0-1000) per policy: three seeds of (clean, color_hard, video).
WALKER = {"lfs": [(700, 150, 90), (650, 120, 60), (720, 180, 30)],
          "lfs_aug": [(880, 300, 200), (900, 250, 260), (860, 280, 230)],
          "lfs_jitter": [(850, 600, 350), (830, 550, 300), (870, 500, 330)],
          "lfs_overlay": [(840, 420, 480), (820, 380, 450), (860, 400, 470)]}
FINGER = {p: [(c - 100, k - 20, v + 10) for c, k, v in runs] for p, runs in WALKER.items()}
FINGER["lfs"] = [(500, 100, 40), (560, 140, 80), (530, 90, 50)]


# Zero-action returns per task (the floor; fabricated here, measured by `floor_on_eval_seeds`).
FLOORS = {"dmc_walker_stand": 137.0, "dmc_finger_spin": 3.0}


def robustness_study(dataset: str, figures: dict) -> dict:
    return {"study": {"dataset": dataset, "description": dataset, "policies": POLICIES, "seeds": [1, 2, 3],
                      "eval_domains": DOMAINS},
            "results": {p: [run(*values) for values in runs] for p, runs in figures.items()},
            "floor": {"return": FLOORS[dataset], "episodes": 10}}


def percent(returns: list[float]) -> list[float]:
    return [r / 10 for r in returns]  # 100 * return / 1000


def rows_of(text: str) -> dict[str, str]:
    return {line.split(" | ")[0].strip("| "): line for line in text.splitlines() if line.startswith("| ")}


def test_table3_pools_tasks_and_seeds_with_the_papers_figures_beside(tmp_path):
    studies = [robustness_study("dmc_walker_stand", WALKER), robustness_study("dmc_finger_spin", FINGER)]
    path = write_robustness_report(studies, tmp_path, "t3", "lerobot report studies=x", "84 px, 3 seeds")
    text = path.read_text()
    assert text.splitlines()[0] == "Produced by `lerobot report studies=x`"
    rows = rows_of(text)
    for policy in POLICIES:
        for k in range(3):  # clean, color_hard, video: six runs (two tasks x three seeds) pooled
            pooled = percent([r[k] for r in WALKER[policy]] + [r[k] for r in FINGER[policy]])
            assert cell(pooled) in rows[policy], (policy, k)
        assert rows[policy].endswith("| 6 |")
    assert "| 53.1 | 33.0 |" in rows["lfs_jitter"] and "| 39.3 | 46.6 |" in rows["lfs_overlay"]
    assert "| - | - |" in rows["lfs"]  # no figure in the paper's table
    assert "| 37.2 | 9.2 |" in rows["best pre-trained (paper: max of PVR, MVP, R3M)"]
    floor = "| zero actions (floor) | 7.0 | 7.0 | 7.0 | - | - | - |"  # the tasks' mean, (13.7 + 0.3) / 2
    assert rows["zero actions (floor)"] == floor
    per_task = [line for line in text.splitlines() if line.startswith("| dmc_finger_spin | lfs |")]
    assert per_task == [f"| dmc_finger_spin | lfs | {cell(percent([500, 560, 530]))} | "
                        f"{cell(percent([100, 140, 90]))} | {cell(percent([40, 80, 50]))} |"]
    assert "| dmc_walker_stand | zero actions (floor) | 13.7 | 13.7 | 13.7 |" in text
    runs = 2 * 4 * 3
    assert f"Total wall time of the runs (their recorded `wall_s`, dataset collection not included): " \
           f"{runs * (600 + 60 + 90) / 3600:.1f} h" in text
    assert "scipy.stats.t" in text and "video_easy" in text
    image = matplotlib.image.imread(tmp_path / "t3_bars.png")
    assert image.shape[0] > 100 and image.shape[1] > 300 and image.std() > 0


def test_the_report_shows_each_test_domain_beside_the_clean_frame(tmp_path):
    env = {**load_preset("dataset", "dmc_walker_stand")["env"], "image_size": 32, "render_quality": "fast"}
    seeds = [1000, 1001]
    frames = frames_in_domains(env, DOMAINS, seeds)
    assert {d: f.shape for d, f in frames.items()} == dict.fromkeys(DOMAINS, (2, 1, 32, 32, 3))
    assert all(not (frames["none"] == frames[d]).all() for d in ("color_hard", "video"))
    studies = [robustness_study("dmc_walker_stand", WALKER)]
    path = write_robustness_report(studies, tmp_path, "t3", "cmd", "tiny", {"walker": frames}, seeds)
    text = path.read_text()
    assert "![the test domains](t3_domains.png)" in text
    grid = matplotlib.image.imread(tmp_path / "t3_domains.png")
    assert grid.shape[1] > grid.shape[0] * 0.8 and grid.std() > 0  # 3 columns, 2 rows


DEMOS = {"lfs": {10: [200, 260, 230], 25: [400, 380, 450], 100: [650, 700, 690]},
         "lfs_aug": {10: [300, 250, 280], 25: [560, 600, 590], 100: [860, 880, 900]}}


def demos_study(dataset: str, shift: float) -> dict:
    return {"study": {"dataset": dataset, "description": dataset, "policies": list(DEMOS), "seeds": [1, 2, 3],
                      "demos": [10, 25, 100]},
            "results": {p: [run(v + shift, 0, 0, wall_s=300.0, demos=n) for n, values in by_n.items()
                            for v in values] for p, by_n in DEMOS.items()},
            "floor": {"return": FLOORS[dataset], "episodes": 10}}


def test_data_efficiency_table_and_plot(tmp_path):
    studies = [demos_study("dmc_walker_stand", 0.0), demos_study("dmc_finger_spin", -50.0)]
    text = write_data_efficiency_report(studies, tmp_path, "de", "cmd", "84 px").read_text()
    lines = {tuple(line.split(" | ")[:2]): line for line in text.splitlines() if line.startswith("| ")}
    for policy, by_n in DEMOS.items():
        pooled = [cell(percent(v + [x - 50 for x in v])) for v in by_n.values()]
        assert lines[("| all tasks", policy)] == f"| all tasks | {policy} | " + " | ".join(pooled) + " |"
        finger = [cell(percent([x - 50 for x in v])) for v in by_n.values()]
        assert lines[("| dmc_finger_spin", policy)] == f"| dmc_finger_spin | {policy} | " \
            + " | ".join(finger) + " |"
    assert "| task | policy | 10 demos | 25 demos | 100 demos |" in text
    assert lines[("| all tasks", "zero actions (floor)")].endswith("| 7.0 | 7.0 | 7.0 |")  # (13.7 + 0.3) / 2
    assert lines[("| dmc_finger_spin", "zero actions (floor)")].endswith("| 0.3 | 0.3 | 0.3 |")
    assert f"{2 * 2 * 9 * 300 / 3600:.1f} h" in text
    image = matplotlib.image.imread(tmp_path / "de_demos.png")
    assert image.shape[1] > 500 and image.std() > 0  # all tasks + two task panels


def test_an_unfinished_task_is_left_out_of_the_pooled_cells_it_has_not_reached(tmp_path):
    walker = demos_study("dmc_walker_stand", 0.0)
    finger = demos_study("dmc_finger_spin", -50.0)  # so far: lfs's 100-demo seeds 1 and 2, no lfs_aug
    finger["results"] = {"lfs": [r for r in finger["results"]["lfs"] if r["demos"] == 100][:2]}
    text = write_data_efficiency_report([walker, finger], tmp_path, "de", "cmd", "84 px").read_text()
    lines = {tuple(line.split(" | ")[:2]): line for line in text.splitlines() if line.startswith("| ")}
    assert lines[("| all tasks", "lfs")] == "| all tasks | lfs | - | - | - |"  # walker 3 runs, finger 2
    assert lines[("| all tasks", "lfs_aug")] == "| all tasks | lfs_aug | - | - | - |"
    finger_lfs = f"| dmc_finger_spin | lfs | - | - | {cell(percent([600, 650]))} |"
    assert lines[("| dmc_finger_spin", "lfs")] == finger_lfs
    finger["results"]["lfs"].append(run(640, 0, 0, demos=100))  # its third seed: 100 demos pool again
    text = write_data_efficiency_report([walker, finger], tmp_path, "de", "cmd", "84 px").read_text()
    pooled = cell(percent(DEMOS["lfs"][100] + [600, 650, 640]))
    assert f"| all tasks | lfs | - | - | {pooled} |" in text
    assert matplotlib.image.imread(tmp_path / "de_demos.png").std() > 0

    studies = [robustness_study("dmc_walker_stand", WALKER), robustness_study("dmc_finger_spin", FINGER)]
    studies[1]["results"]["lfs_jitter"] = studies[1]["results"]["lfs_jitter"][:1]
    rows = rows_of(write_robustness_report(studies, tmp_path, "t3", "cmd", "84 px").read_text())
    jitter = rows["lfs_jitter"]  # walker 3 runs, finger 1: not pooled
    assert jitter.startswith("| lfs_jitter | - | - | - |") and jitter.endswith("| 0 |")
    assert cell(percent([r[0] for r in WALKER["lfs"]] + [r[0] for r in FINGER["lfs"]])) in rows["lfs"]


def test_report_command_picks_the_layout_from_the_studies(tmp_path, capsys):
    folders = {}
    for name, study in (("robustness_walker_stand", robustness_study("dmc_walker_stand", WALKER)),
                        ("data_efficiency_walker_stand", demos_study("dmc_walker_stand", 0.0))):
        folders[name] = tmp_path / name
        folders[name].mkdir()
        unmeasured = {k: v for k, v in study.items() if k != "floor"}  # the report measures the floor
        unmeasured["study"] = load_preset("study", name)  # run as that preset (the report checks it)
        (folders[name] / "study.json").write_text(json.dumps(unmeasured))
    code = main(["report", "studies=data_efficiency_walker_stand",
                 f"study_dirs={folders['data_efficiency_walker_stand']}", f"output_dir={tmp_path / 'out'}"])
    assert code == 0 and (tmp_path / "out" / "data_efficiency_cpu_demos.png").is_file()
    measured = json.loads((folders["data_efficiency_walker_stand"] / "floor.json").read_text())
    row = f"| dmc_walker_stand | zero actions (floor) | {measured['return'] / 10:.1f} |"
    assert row in (tmp_path / "out" / "data_efficiency_cpu.md").read_text()
    code = main(["report", "studies=robustness_walker_stand,data_efficiency_walker_stand",
                 f"study_dirs={folders['robustness_walker_stand']},{folders['data_efficiency_walker_stand']}"])
    assert code == 2 and "mixes kinds of study" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["robustness_walker_stand", "robustness_finger_spin"])
def test_robustness_presets_evaluate_four_policies_in_three_domains(name):
    preset = load_preset("study", name)
    assert preset["policies"] == POLICIES and preset["eval_domains"] == DOMAINS
    assert preset["seeds"] == [1, 2, 3]
    assert preset["train"] == load_preset("study", "table2_walker_stand")["train"]  # Table 2's scale


def test_a_robustness_study_stands_for_its_task_in_table2_with_its_clean_runs(tmp_path, capsys):
    """Finger spin's Table 2 row is the robustness study's lfs and lfs_aug runs (the same runs: Table 2's
    scale, clean evaluations); its other policies are listed beside."""
    folders = []
    walker = {p: WALKER[p] for p in ("lfs", "lfs_aug")}
    for name, study in (("table2_walker_stand", robustness_study("dmc_walker_stand", walker)),
                        ("robustness_finger_spin", robustness_study("dmc_finger_spin", FINGER))):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "study.json").write_text(json.dumps({**study, "study": load_preset("study", name)}))
        folders.append(folder)
    assert main(["report", "studies=table2_walker_stand,robustness_finger_spin",
                 f"study_dirs={','.join(map(str, folders))}", f"output_dir={tmp_path / 'out'}"]) == 0
    text = (tmp_path / "out" / "table2_cpu.md").read_text()
    finger = next(line for line in text.splitlines() if line.startswith("| dmc_finger_spin | 6 ep, 84 px |"))
    clean = {p: [float(r[0]) for r in FINGER[p]] for p in POLICIES}
    assert f"| {t_interval(clean['lfs'])[0]:.1f} [" in finger
    assert "| 647.6 | 661.4 |" in finger  # the paper's finger spin row
    for other in ("lfs_jitter", "lfs_overlay"):
        mean = sum(clean[other]) / 3
        row = f"| dmc_finger_spin | 6 ep, 84 px | {other} | {mean:.1f} ["
        assert any(line.startswith(row) for line in text.splitlines())
