"""Evaluation across the cores gives each seed the result it gets when evaluated alone."""

from __future__ import annotations

import json

import pytest
from lerobot.policies.factory import make_policy, make_policy_config, make_pre_post_processors

import lerobot_policy_lfs  # noqa: F401  (registration)
from lfs_lerobot.envs.configuration_envs import LfsDmcEnvConfig
from lfs_lerobot.evaluation import Evaluator

# walker-stand's reward is dense, so every seed (initial pose) and every action shows in the return.
ENV = {"type": "lfs_dmc", "task": "walker_stand", "cameras": ["side"], "image_size": 32, "episode_length": 15,
       "render_quality": "fast"}


@pytest.fixture(scope="module")
def saved_policy(tmp_path_factory):
    """An untrained lfs_aug policy for the env, saved as lerobot-train saves a checkpoint."""
    env_cfg = LfsDmcEnvConfig(**{k: v for k, v in ENV.items() if k != "type"})
    cfg = make_policy_config("lfs_aug", device="cpu", push_to_hub=False)
    policy = make_policy(cfg, env_cfg=env_cfg)
    preprocessor, postprocessor = make_pre_post_processors(cfg, dataset_stats=None)
    model_dir = tmp_path_factory.mktemp("policy")
    for part in (policy, preprocessor, postprocessor):
        part.save_pretrained(model_dir)
    return model_dir


def test_parallel_envs_give_each_seed_its_sequential_result(saved_policy, tmp_path):
    import torch

    threads = torch.get_num_threads()
    per_seed = {}
    # (envs, the policy's torch threads): the defaults, and one env with two threads (as before)
    for batch_size, torch_threads in ((1, None), (2, None), (1, 2)):
        with Evaluator(ENV, episodes=4, seed=1000, batch_size=batch_size, device="cpu",
                       torch_threads=torch_threads) as evaluator:
            for repeat in range(2):  # the same envs serve several checkpoints: results do not drift
                info = evaluator.evaluate(saved_policy, tmp_path / f"b{batch_size}-{repeat}")
                per_seed[batch_size, torch_threads, repeat] = {e["seed"]: e["sum_reward"]
                                                               for e in info["per_episode"]}
                assert torch.get_num_threads() == threads  # restored after the evaluation
    sequential = per_seed[1, None, 0]
    assert list(sequential) == [1000, 1001, 1002, 1003]
    assert len({round(r, 3) for r in sequential.values()}) == 4  # four different scenes
    for key, returns in per_seed.items():
        assert returns == pytest.approx(sequential, abs=1e-4), key
    written = json.loads((tmp_path / "b2-0" / "eval_info.json").read_text())
    assert written["overall"]["n_episodes"] == 4
    assert written["overall"]["avg_sum_reward"] == pytest.approx(sum(per_seed[2, None, 0].values()) / 4)


def test_a_small_evaluation_steps_its_one_env_in_this_process(saved_policy, tmp_path):
    import gymnasium as gym

    # 4 episodes of 15 steps render in a fraction of a second: starting 2 env workers would cost seconds
    with Evaluator(ENV, episodes=4, seed=1000, device="cpu") as evaluator:
        assert evaluator.batch_size == 1 and isinstance(evaluator.vec_env, gym.vector.SyncVectorEnv)
        info = evaluator.evaluate(saved_policy, tmp_path)
    assert [e["seed"] for e in info["per_episode"]] == [1000, 1001, 1002, 1003]
