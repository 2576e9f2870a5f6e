"""State-BC learnability check on a tiny real dataset."""

from __future__ import annotations

import numpy as np
import torch

from lfs_lerobot.analysis.learnability import load_state_action, state_bc_check, train_state_policy
from lfs_lerobot.dataset_meta import read_metadata
from lfs_lerobot.envs.factory import make_env, make_env_config


def test_dataset_records_the_true_state_the_oracle_saw(tiny_reacher_dataset):
    states, actions = load_state_action(tiny_reacher_dataset)
    metadata = read_metadata(tiny_reacher_dataset)
    env = make_env(make_env_config({**metadata["env"], "cameras": []}))
    env.reset(seed=metadata["episodes"][0]["seed"])
    np.testing.assert_allclose(states[0], env.unwrapped.state_vector(), atol=1e-6)
    assert states.shape == (len(actions), 6)  # reacher: position 2 + to_target 2 + velocity 2


def test_state_policy_fits_the_demos_better_than_their_mean(tiny_reacher_dataset):
    states, actions = load_state_action(tiny_reacher_dataset)
    policy = train_state_policy(states, actions, steps=300, batch_size=16)
    with torch.no_grad():
        fitted = policy(torch.as_tensor(states)).numpy()
    assert np.mean((fitted - actions) ** 2) < 0.5 * np.mean((actions - actions.mean(0)) ** 2)


def test_check_reports_oracle_and_clone_side_by_side(tiny_reacher_dataset):
    result = state_bc_check(tiny_reacher_dataset, episodes=2, steps=50)
    metadata = read_metadata(tiny_reacher_dataset)
    assert result.oracle_return == metadata["mean_return"]
    assert result.episodes == 2 and result.train_samples == 2 * 12
    assert 0.0 <= result.bc_return <= 2 * 12  # reacher pays at most 1 per control step, 2 per action


def test_perturbed_demos_are_compared_with_the_oracle_run_on_the_clones_seeds(tmp_path):
    from support import reacher_plan

    from lfs_lerobot.analysis.learnability import evaluate_on_true_state
    from lfs_lerobot.collect import collect
    from lfs_lerobot.oracles.factory import make_oracle

    plan = reacher_plan(tmp_path / "dart")
    plan.action_noise = 1.0
    root = collect(plan)
    metadata = read_metadata(root)
    assert metadata["action_noise"] == 1.0
    result = state_bc_check(root, episodes=2, steps=50)
    oracle = make_oracle(plan.oracle)
    expected = evaluate_on_true_state(oracle.act, metadata["env"], 2, reset=oracle.reset)
    assert (result.oracle_return, result.oracle_success) == expected
    assert result.demo_return == metadata["mean_return"]
