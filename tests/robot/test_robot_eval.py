"""Twin dataset -> lfs_aug for a few steps (lerobot-train + lerobot-eval on lfs_xarm_sim) -> on-robot eval."""

import json

import pytest
from support import assert_versions, expected_checkpoint_sha256, expected_fingerprint

from lfs_lerobot.cli import main
from lfs_lerobot.cli.train import lerobot_train_args

pytestmark = pytest.mark.slow


def test_dataset_preset_sets_single_frame_and_one_epoch(twin_dataset, tmp_path):
    args = lerobot_train_args({"policy": "lfs_aug", "dataset": "xarm_pick", "root": str(twin_dataset),
                               "batch_size": "4", "output_dir": str(tmp_path / "r")})
    assert "--policy.n_obs_steps=1" in args and "--env.type=lfs_xarm_sim" in args
    episodes = json.loads((twin_dataset / "meta" / "lfs_lerobot.json").read_text())["episodes"]
    frames = sum(e["length"] for e in episodes)
    assert f"--steps={-(-frames // 4)}" in args  # 1 epoch


def test_train_then_evaluate_on_the_twin_writes_the_results(twin_dataset, tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "policy=lfs_aug", "dataset=xarm_pick", f"root={twin_dataset}", "steps=2",
                 "batch_size=4", "num_workers=0", f"output_dir={run}", "eval_episodes=1", "device=cpu",
                 "protocol=final"]) == 0
    model = run / "checkpoints" / "last" / "pretrained_model"
    assert json.loads((model / "config.json").read_text())["n_obs_steps"] == 1
    assert json.loads((model / "train_config.json").read_text())["env"]["type"] == "lfs_xarm_sim"

    assert main(["eval", f"policy={run}", "robot=xarm7_sim", "task=pick", "trials=2", "episode_length=8",
                 "device=cpu"]) == 0
    report = json.loads((run / "robot_eval_xarm7_sim_pick.json").read_text())
    assert report["trials"] == 2 and report["episode_length"] == 8
    assert [t["seed"] for t in report["per_trial"]] == [1000, 1001]
    assert all(t["judged_by"] == "detector" for t in report["per_trial"])
    record = report["provenance"]
    assert record["eval_seeds"] == [1000, 1001]
    assert record["checkpoint_sha256"] == expected_checkpoint_sha256(model)
    assert record["dataset_root"] == str(twin_dataset)
    assert record["dataset_fingerprint"] == expected_fingerprint(twin_dataset)
    assert_versions(record["versions"])
    assert "xarm7_sim pick:" in capsys.readouterr().out


def test_policy_for_the_other_task_is_refused(twin_dataset, tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "policy=lfs", "dataset=xarm_pick", f"root={twin_dataset}", "steps=1",
                 "batch_size=4", "num_workers=0", f"output_dir={run}", "device=cpu", "protocol=final",
                 "eval_episodes=1"]) == 0
    capsys.readouterr()
    args = ["eval", f"policy={run}", "robot=xarm7_sim", "task=reach", "trials=1", "episode_length=2"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "outputs 4 action values, but task reach takes 3" in err and "Traceback" not in err


def replay_scripted_reach(trials: int, length: int, noise: float = 0.1) -> list[bool]:
    """The scripted demonstrator (noise 0.1 unless given, seed 0) replayed here on a fresh twin reset to
    seeds 1000.., each trial's verdict measured from the world state (end-effector to goal)."""
    import numpy as np

    from lfs_lerobot.robot.configuration_xarm import XarmSimConfig
    from lfs_lerobot.robot.robot_preset import make_robot_config, robot_fields
    from lfs_lerobot.robot.sim.expert import ScriptedExpert
    from lfs_lerobot.robot.sim.robot import XarmSim

    fields = robot_fields("xarm7_sim", "reach", {"image_size": 32})
    config = make_robot_config({**fields, "episode_length": length})
    assert isinstance(config, XarmSimConfig)
    twin, expert = XarmSim(config), ScriptedExpert(noise=noise, seed=0)
    twin.connect()
    verdicts = []
    for i in range(trials):
        twin.reset_episode(1000 + i)
        expert.reset()
        for _ in range(length):
            twin.get_observation()
            twin.send_action(expert.act(twin))
        verdicts.append(bool(np.linalg.norm(twin.world.ee_pos() - twin.world.goal) < config.reach_threshold))
    twin.disconnect()
    return verdicts


def test_scripted_eval_on_the_twin_matches_an_independent_replay(tmp_path):
    """The report's verdicts against the replay above. Two trial lengths, so that both verdicts occur:
    the target rests on the table, about 11 full-speed commands below the home pose, so 6 commands fall
    short of every goal and 14 reach each one."""
    trials, verdicts = 4, []
    for length in (6, 14):
        out = tmp_path / f"length{length}"
        assert main(["eval", "policy=scripted", "robot=xarm7_sim", "task=reach", f"trials={trials}",
                     f"episode_length={length}", "image_size=32", f"output_dir={out}"]) == 0
        report = json.loads((out / "robot_eval_xarm7_sim_reach.json").read_text())
        replayed = replay_scripted_reach(trials, length)
        assert [t["success"] for t in report["per_trial"]] == replayed
        assert [t["seed"] for t in report["per_trial"]] == [1000 + i for i in range(trials)]
        assert report["success_rate"] == sum(replayed) / trials
        assert report["provenance"]["eval_seeds"] == [1000 + i for i in range(trials)]
        assert "checkpoint_sha256" not in report["provenance"]  # the scripted demonstrator has none
        assert_versions(report["provenance"]["versions"])
        verdicts += replayed
    assert True in verdicts and False in verdicts


def test_a_twin_studys_oracle_is_its_demonstrator_without_noise_on_the_runs_seeds(tmp_path):
    """A study of twin data recorded by the scripted demonstrator gets that demonstrator, noise 0, as its
    oracle (the runs' evaluation seeds, the env the runs are evaluated in, no dataset needed): its
    trials against the replay above. Lengths 6 and 14 (as above) so that both verdicts occur."""
    from lfs_lerobot.cli.study import oracle_on_eval_seeds

    trials, verdicts = 4, []
    for length in (6, 14):
        study = {"dataset": "xarm_reach", "record": {"robot": "xarm7_sim", "teleop": "scripted"},
                 "train": {"eval_episodes": trials}}
        selection = {"dataset": "xarm_reach", "episode_length": str(length)}
        figure = oracle_on_eval_seeds(study, selection, tmp_path / f"length{length}")
        replayed = replay_scripted_reach(trials, length, noise=0.0)
        assert [r == 1.0 for r in figure["returns"]] == replayed
        assert figure["success"] == sum(replayed) / trials and figure["first_seed"] == 1000
        assert json.loads((tmp_path / f"length{length}" / "oracle.json").read_text()) == figure
        verdicts += replayed
    assert True in verdicts and False in verdicts
