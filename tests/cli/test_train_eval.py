"""The whole path through LeRobot's own scripts: collect -> lerobot-train -> lerobot-eval."""

import json
import shlex
import shutil

import pytest
from support import assert_versions, expected_checkpoint_sha256, expected_fingerprint, read_rrd

from lfs_lerobot.cli import main
from lfs_lerobot.cli.train import lerobot_train_args

pytestmark = pytest.mark.slow


def test_train_then_eval_round_trip(tmp_path, tiny_reacher_dataset, capsys):
    root = str(tiny_reacher_dataset)
    run_dir = tmp_path / "my run's folder"  # a space and a quote: the printed command must quote them
    args = ["policy=lfs_aug", "dataset=dmc_reacher_easy", f"root={root}", "steps=4", "batch_size=4",
            "num_workers=0", f"output_dir={run_dir}", "eval_episodes=1", "device=cpu", "protocol=final"]
    expected = lerobot_train_args(dict(a.split("=", 1) for a in args))
    code = main(["train", *args])
    assert code == 0
    printed = capsys.readouterr().out
    line = next(x for x in printed.splitlines() if x.strip().startswith("LFS_FRAME_CACHE=1 LFS_TRAIN_LOSS="))
    # Copied into a shell, it is the same command, with the frame cache's and the loss record's variables.
    loss_file = (run_dir / "train_loss.jsonl").resolve()
    assert shlex.split(line) == ["LFS_FRAME_CACHE=1", f"LFS_TRAIN_LOSS={loss_file}", "MALLOC_MMAP_MAX_=0",
                                 f"MALLOC_TRIM_THRESHOLD_={1 << 40}", "lerobot-train", *expected]
    assert f"--output_dir={run_dir}" in expected
    model = run_dir / "checkpoints" / "last" / "pretrained_model"
    config = json.loads((model / "config.json").read_text())
    assert config["type"] == "lfs_aug" and config["augmentation"] == "shift"
    train_config = json.loads((model / "train_config.json").read_text())
    assert train_config["env"]["image_size"] == 32 and train_config["env"]["episode_length"] == 12
    assert train_config["steps"] == 4
    assert train_config["env_eval_freq"] == 0  # no in-loop evaluation on the training seed's scenes
    protocol = json.loads((run_dir / "protocol.json").read_text())  # one evaluation, fixed seeds 1000+
    assert [e["step"] for e in protocol["evaluations"]] == [4]
    line = next(x for x in printed.splitlines() if x.strip().startswith("lerobot-eval "))
    evaluated = shlex.split(line)  # the protocol's evaluation, as one lerobot-eval command per checkpoint
    assert "--policy.path=CHECKPOINT" in evaluated and "--seed=1000" in evaluated
    assert "--env.image_size=32" in evaluated and "--eval.n_episodes=1" in evaluated

    rrd = tmp_path / "rollout.rrd"
    code = main(["eval", f"policy={run_dir}", "episodes=2", f"viz={rrd}", f"output_dir={tmp_path / 'eval'}",
                 "device=cpu"])
    assert code == 0
    info = json.loads((tmp_path / "eval" / "eval_info.json").read_text())
    assert info["overall"]["n_episodes"] == 2
    record = json.loads((tmp_path / "eval" / "provenance.json").read_text())
    assert record["eval_seeds"] == [1000, 1001] and record["checkpoint"] == str(model)
    assert record["checkpoint_sha256"] == expected_checkpoint_sha256(model)
    assert record["dataset_fingerprint"] == expected_fingerprint(tiny_reacher_dataset)
    assert_versions(record["versions"])
    rows = read_rrd(rrd)
    for episode in (0, 1):  # one entity tree per evaluation episode, every step's frame and action
        assert len(rows[f"/episode_{episode}/camera/fixed"]) == 12
        assert len(rows[f"/episode_{episode}/action/shoulder"]) == 12
        assert f"/episode_{episode}/summary" in rows


def test_epochs_convert_to_steps_from_the_dataset_size(tiny_reacher_dataset, tmp_path):
    values = {"policy": "lfs_aug", "dataset": "dmc_reacher_easy", "root": str(tiny_reacher_dataset),
              "epochs": "10", "batch_size": "5", "output_dir": str(tmp_path / "r")}
    args = lerobot_train_args({**values, "protocol": "final"})
    assert "--steps=48" in args  # ceil(10 epochs * 24 frames / 5)
    assert "--env.image_size=32" in args and "--env.type=lfs_dmc" in args
    assert "--dataset.root=" + str(tiny_reacher_dataset) in args
    # The paper protocol: 5 evaluations (every 2 epochs), evenly spaced, the last at the end.
    args = lerobot_train_args({**values, "protocol": "paper"})
    assert "--steps=50" in args and "--save_freq=10" in args and "--env_eval_freq=0" in args


def test_existing_output_dir_is_refused(tiny_reacher_dataset, tmp_path, capsys):
    (tmp_path / "taken").mkdir()
    code = main(["train", "policy=lfs", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}",
                 f"output_dir={tmp_path / 'taken'}"])
    assert code == 2 and "already exists" in capsys.readouterr().err


def paper_args(run_dir, dataset) -> list[str]:
    # 24 frames / batch 4 = 6 steps per epoch: 2 epochs, an evaluation after each.
    return ["train", "policy=lfs", "dataset=dmc_reacher_easy", f"root={dataset}", "epochs=2",
            "eval_every_epochs=1", "batch_size=4", "num_workers=0", f"output_dir={run_dir}",
            "eval_episodes=2", "device=cpu"]


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory, tiny_reacher_dataset):
    """One finished run of the paper protocol (the default), shared by the tests that only read it."""
    run_dir = tmp_path_factory.mktemp("paper") / "run"
    assert main(paper_args(run_dir, tiny_reacher_dataset)) == 0
    return run_dir


def test_paper_protocol_evaluates_every_checkpoint_at_its_epoch(paper_run):
    run_dir = paper_run
    report = json.loads((run_dir / "protocol.json").read_text())
    assert [e["step"] for e in report["evaluations"]] == [6, 12]
    assert [e["epoch"] for e in report["evaluations"]] == [1.0, 2.0]
    for evaluation, step in zip(report["evaluations"], (6, 12), strict=True):
        info = json.loads((run_dir / "protocol" / f"step_{step:06d}" / "eval_info.json").read_text())
        assert evaluation["return"] == info["overall"]["avg_sum_reward"]
        assert evaluation["episodes"] == 2 and [e["seed"] for e in info["per_episode"]] == [1000, 1001]


def test_resume_continues_only_a_run_started_with_the_same_settings(paper_run, tmp_path, tiny_reacher_dataset,
                                                                     capsys):
    run_dir = paper_run
    args = paper_args(run_dir, tiny_reacher_dataset)
    assert main([*paper_args(tmp_path / "none", tiny_reacher_dataset), "resume=true"]) == 2
    assert "no checkpoint to resume there" in capsys.readouterr().err
    infos = sorted((run_dir / "protocol").rglob("eval_info.json"))
    stamps = [p.stat().st_mtime_ns for p in infos]
    capsys.readouterr()
    # Finished: nothing is trained or evaluated again.
    assert main([*args, "resume=true"]) == 0
    printed = capsys.readouterr().out
    assert "finished training" in printed and "lerobot-train" not in printed
    assert [p.stat().st_mtime_ns for p in infos] == stamps
    # 3 epochs are 18 steps, not the 12 the run was started with: refused, the run untouched.
    assert main([("epochs=3" if a == "epochs=2" else a) for a in args] + ["resume=true"]) == 2
    line = capsys.readouterr().err.strip()
    assert "was started with steps=12" in line and "these keys give steps=18" in line
    assert [p.stat().st_mtime_ns for p in infos] == stamps


def test_top3_of_five_evaluations_that_are_not_the_last_three(tmp_path, tiny_walker_dataset):
    """Two trained models A, B placed as checkpoints A B A B A, evaluated end to end by LeRobot's eval loop:
    copies score the same on the fixed seeds, and the reported mean is of the 3 best, whichever of A
    and B is better (A: steps 1, 3, 5; B: steps 2, 4 plus one A), never of the last 3."""
    from lfs_lerobot.cli.train import TrainPlan
    from lfs_lerobot.lerobot_scripts import run_script
    from lfs_lerobot.protocol import ProtocolConfig, Schedule, run_protocol

    trained = tmp_path / "trained"
    plan = TrainPlan({"policy": "lfs", "dataset": "dmc_walker_stand", "root": str(tiny_walker_dataset),
                      "steps": "4", "batch_size": "4", "num_workers": "0", "output_dir": str(trained),
                      "eval_episodes": "2", "device": "cpu", "protocol": "final", "lr": "0.01"})
    assert run_script("lerobot-train", [*plan.lerobot_train_args(), "--save_freq=2"]) == 0
    models = {"A": trained / "checkpoints" / "000002", "B": trained / "checkpoints" / "000004"}
    run_dir = tmp_path / "run"
    order = "ABABA"
    for step, name in enumerate(order, start=1):
        shutil.copytree(models[name], run_dir / "checkpoints" / f"{step:06d}")
    config = ProtocolConfig(protocol="paper", eval_episodes=2, metric="return", max_return=1000)
    summary = run_protocol(run_dir, plan.dataset.metadata["env"], Schedule(5, 1, 1.0), config, device="cpu")

    returns = [e["return"] for e in summary["evaluations"]]
    assert [e["step"] for e in summary["evaluations"]] == [1, 2, 3, 4, 5]
    for step, value in enumerate(returns, start=1):  # what LeRobot's eval loop gave each checkpoint
        info = json.loads((run_dir / "protocol" / f"step_{step:06d}" / "eval_info.json").read_text())
        assert value == info["overall"]["avg_sum_reward"]
        assert [e["seed"] for e in info["per_episode"]] == [1000, 1001]
    a, b = returns[0], returns[1]
    assert returns == pytest.approx([a, b, a, b, a], abs=1e-6)  # same weights, same seeds, same return
    assert a != pytest.approx(b, abs=1e-3)  # A and B differ (walker's reward is dense)
    expected = (3 * a) / 3 if a > b else (2 * b + a) / 3
    assert summary["top_k_mean"] == pytest.approx(expected)
    assert summary["top_k_mean"] != pytest.approx(sum(returns[-3:]) / 3)  # not the last three
    assert summary["normalized_top_k_mean"] == pytest.approx(expected / 1000)
    written = json.loads((run_dir / "protocol.json").read_text())
    assert written["top_k_mean"] == summary["top_k_mean"]

    # Provenance, read back: the seeds the episodes ran on, each checkpoint's hash, the data, the versions.
    hashes = [e["checkpoint_sha256"] for e in written["evaluations"]]
    assert hashes[0] == expected_checkpoint_sha256(run_dir / "checkpoints" / "000001" / "pretrained_model")
    assert hashes == [hashes[0], hashes[1]] * 2 + [hashes[0]] and hashes[0] != hashes[1]
    record = written["provenance"]
    assert record["eval_seeds"] == [1000, 1001]
    assert record["dataset_root"] == str(tiny_walker_dataset)
    assert record["dataset_fingerprint"] == expected_fingerprint(tiny_walker_dataset)
    assert_versions(record["versions"])
