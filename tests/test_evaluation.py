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
    # (envs, the policy's torch threads): the defaults, and one env with two threads (as before). The
    # same envs serve several checkpoints, and results do not drift: two evaluations on each default
    # (on 2 busy cores, two torch threads spin: one evaluation of that case takes seconds).
    for batch_size, torch_threads, repeats in ((1, None, 2), (2, None, 2), (1, 2, 1)):
        with Evaluator(ENV, episodes=4, seed=1000, batch_size=batch_size, device="cpu",
                       torch_threads=torch_threads) as evaluator:
            for repeat in range(repeats):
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


def test_parallel_envs_fork_from_a_server_that_imported_this_package_but_not_the_simulator():
    """The parallel envs' workers (and the collection's) are children of the forkserver, which imported
    the envs' configs and the collection (torch and LeRobot with them) before it forked them, and not
    the simulator's renderer, whose EGL display each worker opens for itself."""
    import os

    from lfs_lerobot.workers import forkserver_context

    modules = ("lfs_lerobot.collect", "lfs_lerobot.envs.configuration_envs", "lerobot.envs.configs",
               "dm_control.suite", "OpenGL.EGL")
    with forkserver_context().Pool(1) as pool:
        # eval, a builtin: unpickling the call imports nothing in the worker
        parent, imported = pool.apply(eval, (f"(__import__('os').getppid(), [m in __import__('sys').modules "
                                             f"for m in {modules!r}])",))
    assert parent != os.getpid()  # forked from the server, not from this process
    assert dict(zip(modules, imported, strict=True)) == {
        "lfs_lerobot.collect": True, "lfs_lerobot.envs.configuration_envs": True,
        "lerobot.envs.configs": True, "dm_control.suite": False, "OpenGL.EGL": False}


def test_a_worker_starts_with_its_callers_environment_as_it_is_now(monkeypatch):
    """Forked from the server, a worker inherits the server's environment: once the caller's changed
    (a test's $HF_LEROBOT_HOME, say), the next worker comes from a server started anew."""
    from lfs_lerobot.workers import forkserver_context

    seen = []
    for value in ("first", "second", "second"):
        monkeypatch.setenv("LFS_WORKERS_TEST_MARK", value)
        with forkserver_context().Pool(1) as pool:
            seen.append(pool.apply(eval, ("(__import__('os').environ.get('LFS_WORKERS_TEST_MARK'), "
                                          "__import__('os').getppid())",)))
    assert [value for value, _ in seen] == ["first", "second", "second"]
    assert seen[0][1] != seen[1][1] == seen[2][1]  # a new server for the new environment, then kept
