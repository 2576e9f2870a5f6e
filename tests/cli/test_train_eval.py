"""The whole path through LeRobot's own scripts: collect -> lerobot-train -> lerobot-eval."""

import json
import shlex

import pytest
from support import read_rrd

from lfs_lerobot.cli import main
from lfs_lerobot.cli.train import lerobot_train_args

pytestmark = pytest.mark.slow


def test_train_then_eval_round_trip(tmp_path, tiny_reacher_dataset, capsys):
    root = str(tiny_reacher_dataset)
    run_dir = tmp_path / "run"
    code = main(["train", "policy=lfs_aug", "dataset=dmc_reacher_easy", f"root={root}", "steps=4",
                 "batch_size=4", "num_workers=0", f"output_dir={run_dir}", "eval_episodes=1", "device=cpu",
                 "protocol=final"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "lerobot-train --policy.type=lfs_aug" in printed
    model = run_dir / "checkpoints" / "last" / "pretrained_model"
    config = json.loads((model / "config.json").read_text())
    assert config["type"] == "lfs_aug" and config["augmentation"] == "shift"
    train_config = json.loads((model / "train_config.json").read_text())
    assert train_config["env"]["image_size"] == 32 and train_config["env"]["episode_length"] == 12
    assert train_config["steps"] == 4
    assert train_config["env_eval_freq"] == 0  # no in-loop evaluation on the training seed's scenes
    protocol = json.loads((run_dir / "protocol.json").read_text())  # one evaluation, fixed seeds 1000+
    assert [e["step"] for e in protocol["evaluations"]] == [4]
    assert "lerobot-eval --policy.path=" in printed and "--seed=1000" in printed

    rrd = tmp_path / "rollout.rrd"
    code = main(["eval", f"policy={run_dir}", "episodes=2", f"viz={rrd}", f"output_dir={tmp_path / 'eval'}",
                 "device=cpu"])
    assert code == 0
    info = json.loads((tmp_path / "eval" / "eval_info.json").read_text())
    assert info["overall"]["n_episodes"] == 2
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
    assert shlex.join(args)  # printable as one shell line
    # The paper protocol: 5 evaluations (every 2 epochs), evenly spaced, the last at the end.
    args = lerobot_train_args({**values, "protocol": "paper"})
    assert "--steps=50" in args and "--save_freq=10" in args and "--env_eval_freq=0" in args


def test_existing_output_dir_is_refused(tiny_reacher_dataset, tmp_path, capsys):
    (tmp_path / "taken").mkdir()
    code = main(["train", "policy=lfs", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}",
                 f"output_dir={tmp_path / 'taken'}"])
    assert code == 2 and "already exists" in capsys.readouterr().err


def test_paper_protocol_evaluates_every_checkpoint_and_reports_the_top3_mean(tmp_path, tiny_reacher_dataset):
    run_dir = tmp_path / "run"
    # 24 frames / batch 4 = 6 steps per epoch: 2 epochs, an evaluation after each.
    code = main(["train", "policy=lfs", "dataset=dmc_reacher_easy", f"root={tiny_reacher_dataset}",
                 "epochs=2",
                 "eval_every_epochs=1", "batch_size=4", "num_workers=0", f"output_dir={run_dir}",
                 "eval_episodes=2", "device=cpu", "protocol=paper"])
    assert code == 0
    report = json.loads((run_dir / "protocol.json").read_text())
    assert [e["step"] for e in report["evaluations"]] == [6, 12]
    assert [e["epoch"] for e in report["evaluations"]] == [1.0, 2.0]
    for evaluation, step in zip(report["evaluations"], (6, 12), strict=True):
        info = json.loads((run_dir / "protocol" / f"step_{step:06d}" / "eval_info.json").read_text())
        assert evaluation["return"] == info["overall"]["avg_sum_reward"]
        assert evaluation["episodes"] == 2
    returns = [e["return"] for e in report["evaluations"]]
    assert report["top_k_mean"] == pytest.approx(sum(returns) / 2)
    assert report["normalized_top_k_mean"] == pytest.approx(report["top_k_mean"] / 1000)
