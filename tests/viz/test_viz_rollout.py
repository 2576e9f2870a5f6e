"""RerunRolloutRecorder: episodes played by an env, written to one .rrd and read back."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
from rerun.experimental import RrdReader

from lfs_lerobot.envs.factory import make_env, make_env_config
from lfs_lerobot.viz.rollout import RerunRolloutRecorder

STEPS = 5  # the env's time limit


def _play(env, steps: int, seed: int) -> dict:
    """One episode of random actions: `steps` at most, fewer if the env ends it."""
    obs, _ = env.reset(seed=seed, options={"lerobot_new_rollout": True})
    env.action_space.seed(seed)
    played = {"first_image": obs["pixels"]["fixed"], "actions": [], "rewards": []}
    for _ in range(steps):
        action = env.action_space.sample()
        _, reward, terminated, truncated, _ = env.step(action)
        played["actions"].append(action)
        played["rewards"].append(reward)
        if terminated or truncated:
            break
    return played


@pytest.mark.parametrize("construction", ["wrapper_outside", "env_rerun_path"])
def test_rollout_recorder_round_trip(construction, rrd, tmp_path):
    path = tmp_path / "nested" / "rollout.rrd"
    settings = rrd.env_settings(episode_length=STEPS)
    if construction == "wrapper_outside":  # sees the TimeLimit's truncation
        env = RerunRolloutRecorder(make_env(make_env_config(settings)), str(path))
    else:  # `--env.rerun_path`: inside the TimeLimit, so episodes end at the next reset / close
        env = make_env(make_env_config({**settings, "rerun_path": str(path)}))
    env.reset(seed=99)  # a bare reset, never stepped: must not count as an episode
    episodes = [_play(env, 10, seed=0)]
    if construction == "wrapper_outside":  # a finished episode is on disk before close()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no footer yet": stream() reads such a file anyway
            assert "/episode_0/summary" in RrdReader(path).stream().collect().summary()
    episodes.append(_play(env, 3, seed=1))
    env.close()

    leaves = ("camera/fixed", "action/shoulder", "action/wrist", "reward", "return", "success", "summary")
    expected = {f"/episode_{k}/{leaf}" for k in (0, 1) for leaf in leaves}
    assert expected <= set(RrdReader(path).store().schema().entity_paths())
    rows = rrd.read(path, timeline="frame")
    assert "/episode_2/camera/fixed" not in rows
    fps = env.unwrapped.metadata["render_fps"]
    for k, (played, length) in enumerate(zip(episodes, (STEPS, 3), strict=True)):
        root = f"/episode_{k}"
        cams = rows[f"{root}/camera/fixed"]
        assert len(cams) == len(played["actions"]) == length
        assert [r["frame"] for r in cams] == list(range(length))
        assert [r["time"].total_seconds() for r in cams] == pytest.approx([t / fps for t in range(length)])
        np.testing.assert_array_equal(rrd.image(cams[0]), played["first_image"])
        actions = np.asarray(played["actions"])
        for i, name in enumerate(["shoulder", "wrist"]):
            np.testing.assert_allclose([rrd.scalar(r) for r in rows[f"{root}/action/{name}"]], actions[:, i])
        np.testing.assert_allclose([rrd.scalar(r) for r in rows[f"{root}/reward"]], played["rewards"])
        returns = [rrd.scalar(r) for r in rows[f"{root}/return"]]
        np.testing.assert_allclose(returns, np.cumsum(played["rewards"]))
        assert [rrd.scalar(r) for r in rows[f"{root}/success"]] == [0.0] * length
        summary = rows[f"{root}/summary"][0]["TextDocument:text"][0]
        assert f"length: {length}" in summary and "success: False" in summary


def test_rollout_file_complete_without_close(rrd, tmp_path):
    # The process exits without env.close(): the last episode's summary and the footer still land.
    path = tmp_path / "unclosed.rrd"
    settings = {**rrd.env_settings(episode_length=STEPS), "rerun_path": str(path)}
    script = textwrap.dedent(f"""
        from lfs_lerobot.envs.factory import make_env, make_env_config
        env = make_env(make_env_config({settings!r}))
        for seed in (0, 1):
            env.reset(seed=seed)
            for _ in range(2):
                env.step(env.action_space.sample())
    """)
    subprocess.run([sys.executable, "-c", script], check=True, timeout=120)
    rows = rrd.read(path)  # RrdReader(...).store() needs the footer
    assert len(rows["/episode_1/camera/fixed"]) == 2
    assert "length: 2" in rows["/episode_1/summary"][0]["TextDocument:text"][0]
