"""A study's floor: all-zero actions on its evaluation seeds, against dm_control's own suite run by hand."""

import json

import numpy as np
from dm_control import suite

from lfs_lerobot.cli.study import floor_on_eval_seeds
from lfs_lerobot.protocol import FIRST_EVAL_SEED


def zero_action_return(domain: str, task: str, seed: int) -> float:
    """One dm_control episode (its own 1000-step limit) with zero actions, the task seeded with `seed`."""
    env = suite.load(domain, task, task_kwargs={"random": seed})
    time_step = env.reset()
    zeros = np.zeros(env.action_spec().shape)
    total = 0.0
    while not time_step.last():
        time_step = env.step(zeros)
        total += time_step.reward or 0.0
    return total


def test_the_floor_is_the_zero_action_return_on_the_evaluation_seeds_and_is_cached(tmp_path):
    study = {"dataset": "dmc_walker_stand", "train": {"eval_episodes": 2}}
    floor = floor_on_eval_seeds(study, tmp_path)
    expected = [zero_action_return("walker", "stand", FIRST_EVAL_SEED + i) for i in range(2)]
    assert np.allclose(floor["returns"], expected)
    assert floor["return"] == np.mean(floor["returns"]) and floor["episodes"] == 2
    assert expected[0] != expected[1] and min(expected) > 0  # the seeds' initial states differ; standing pays
    cached = tmp_path / "floor.json"
    assert json.loads(cached.read_text()) == floor
    cached.write_text(json.dumps({**floor, "return": -1.0}))  # a second call reads the cache, runs nothing
    assert floor_on_eval_seeds(study, tmp_path)["return"] == -1.0


def test_a_floor_cached_on_another_episode_count_is_measured_again(tmp_path):
    (tmp_path / "floor.json").write_text(json.dumps(
        {"return": -1.0, "success": 0.0, "episodes": 5, "first_seed": FIRST_EVAL_SEED,
         "returns": [-1.0] * 5}))
    floor = floor_on_eval_seeds({"dataset": "dmc_walker_stand", "train": {"eval_episodes": 1}}, tmp_path)
    assert floor["episodes"] == 1
    assert np.allclose(floor["returns"], [zero_action_return("walker", "stand", FIRST_EVAL_SEED)])
    assert json.loads((tmp_path / "floor.json").read_text()) == floor
