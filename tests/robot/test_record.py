"""`lerobot record` through the real lerobot-record on the twin: a loadable dataset, and resume."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from lerobot.datasets import LeRobotDataset
from support import ctrl_c_enabled
from twin_recording import TINY, record_args

from lfs_lerobot.cli import main
from lfs_lerobot.cli.record import RecordPlan
from lfs_lerobot.dataset_meta import recorded_episodes

pytestmark = pytest.mark.slow
HOME = [0.4, 0.0, 0.25]


def load(root: Path) -> LeRobotDataset:
    return LeRobotDataset("lfs/xarm_pick", root=root, video_backend="pyav")


def test_recording_gives_a_dataset_that_plain_lerobot_loads(twin_dataset):
    dataset = load(twin_dataset)
    meta = dataset.meta
    assert meta.total_episodes == 2 and meta.robot_type == "xarm_sim" and meta.fps == 10
    assert meta.features["action"]["names"] == ["delta_x", "delta_y", "delta_z", "gripper"]
    assert meta.features["observation.state"]["names"] == ["ee_x", "ee_y", "ee_z", "gripper_pos"]
    assert meta.camera_keys == ["observation.images.front"]
    lengths = [int(n) for n in meta.episodes["length"]]
    # lerobot-record's loop is timed (episode_time_s), so a loaded machine records fewer frames; the
    # twin never lets an episode run past episode_length commands
    assert all(1 <= n <= TINY["episode_length"] for n in lengths), lengths
    for episode, start in enumerate(np.cumsum([0, *lengths[:-1]])):  # each episode starts at home
        frame = dataset[int(start)]
        assert int(frame["episode_index"]) == episode
        np.testing.assert_allclose(frame["observation.state"][:3].numpy(), HOME, atol=3e-3)
        assert frame["observation.images.front"].shape == (3, 32, 32)
    ours = json.loads((twin_dataset / "meta" / "lfs_lerobot.json").read_text())
    assert ours["env"] == {"type": "lfs_xarm_sim", "task": "pick", "cameras": ["front"], "image_size": 32,
                           "episode_length": 8, "robot": "xarm7_sim"}
    assert [e["length"] for e in ours["episodes"]] == lengths


def test_record_command_line_is_headless_offline_and_unstamped(tmp_path):
    args = RecordPlan({"task": "reach", "root": str(tmp_path / "d")}).lerobot_record_args()
    for flag in ("--robot.type=xarm_sim", "--robot.task=reach", "--teleop.type=scripted",
                 "--dataset.push_to_hub=false", "--dataset.no_stamp=true", "--play_sounds=false",
                 "--dataset.num_episodes=10", "--dataset.episode_time_s=5", "--dataset.reset_time_s=0"):
        assert flag in args
    assert "--resume=true" not in args


def test_bad_choices_are_explained(tmp_path, capsys):
    assert main(["record", "task=reach", "robot=nope"]) == 2
    assert "Valid robot presets: xarm7, xarm7_sim" in capsys.readouterr().err
    # the real arm's preset, its LAN address overridden with loopback (the network guard refuses any other)
    assert main(["record", "task=reach", "robot=xarm7", "teleop=scripted", "--robot.ip=127.0.0.1"]) == 2
    assert "on the real arm use keyboard_ee" in capsys.readouterr().err
    assert main(["record", "task=wave"]) == 2
    assert "task=wave: expected one of reach, pick" in capsys.readouterr().err
    assert main(["collect", "dataset=xarm_pick"]) == 2
    assert "record it with `lerobot record robot=xarm7_sim task=pick" in capsys.readouterr().err.lower()


def test_an_interrupted_recording_resumes_without_losing_saved_episodes(tmp_path):
    root = tmp_path / "xarm_pick"
    lerobot = Path(sys.executable).with_name("lerobot")
    # Like Ctrl-C in a terminal: SIGINT to the whole process group, once episode 0 is saved.
    process = subprocess.Popen([str(lerobot), *record_args(root, episodes=3)], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, start_new_session=True,
                               env={**os.environ, "OMP_NUM_THREADS": "1"}, preexec_fn=ctrl_c_enabled)
    seen = []
    for line in process.stdout:
        seen.append(line)
        if "Recording episode 1" in line:
            os.killpg(process.pid, signal.SIGINT)
            break
    rest = process.stdout.read()
    assert "Recording episode 1" in seen[-1], "".join(seen) + rest
    assert process.wait(timeout=120) != 0
    assert recorded_episodes(root) == 1
    first = load(root)
    first_actions = np.stack([first[i]["action"].numpy() for i in range(first.meta.total_frames)])

    assert main(record_args(root, episodes=3)) == 0  # the same command again: resumes
    resumed = load(root)
    assert resumed.meta.total_episodes == 3
    again = np.stack([resumed[i]["action"].numpy() for i in range(len(first_actions))])
    np.testing.assert_array_equal(again, first_actions)  # episode 0 untouched
    n0 = len(first_actions)  # the resumed run drew new scenes (seed + 1), not episode 0's again
    assert not np.allclose(resumed[n0]["action"].numpy(), first_actions[0])
    assert main(record_args(root, episodes=3)) == 0  # complete: nothing more to record
    assert load(root).meta.total_episodes == 3
