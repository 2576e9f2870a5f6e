"""State-BC learnability check on a tiny real dataset."""

from __future__ import annotations

import numpy as np
import pytest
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


def test_check_reports_oracle_and_clone_side_by_side(tiny_walker_dataset):
    """The clone's figure is its own closed-loop return on seeds 1000, 1001, replayed here by hand
    (walker: a dense reward, so any other seed, state or policy would give another figure)."""
    result = state_bc_check(tiny_walker_dataset, episodes=2, steps=50)
    metadata = read_metadata(tiny_walker_dataset)
    assert result.oracle_return == metadata["mean_return"]
    assert result.episodes == 2 and result.train_samples == 2 * 12
    states, actions = load_state_action(tiny_walker_dataset)
    clone = train_state_policy(states, actions, steps=50, seed=0)  # the same training, deterministic
    env = make_env(make_env_config({**metadata["env"], "cameras": []}))
    returns = []
    for seed in (1000, 1001):
        env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            with torch.no_grad():
                action = clone(torch.as_tensor(env.unwrapped.state_vector(), dtype=torch.float32)[None])[0]
            _, reward, terminated, truncated, _ = env.step(action.numpy())
            total += reward
            done = terminated or truncated
        returns.append(total)
    assert returns[0] != pytest.approx(returns[1]) and min(returns) > 0  # two distinct, non-zero figures
    assert result.bc_return == pytest.approx(np.mean(returns), rel=1e-6)
    assert result.bc_success == 0.0  # DMControl has no success signal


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


def test_blind_actors_ignore_the_state_and_stay_in_the_action_space():
    from lfs_lerobot.analysis.learnability import blind_actor, true_state_episodes
    from lfs_lerobot.presets import load_preset

    settings = load_preset("dataset", "dmc_walker_stand")["env"]
    env = make_env(make_env_config({**settings, "cameras": []}))
    space = env.unwrapped.action_space
    actor = blind_actor("random", seed=3)
    draws = np.stack([actor(env.unwrapped) for _ in range(200)])
    again = blind_actor("random", seed=3)
    assert np.array_equal(draws[0], again(env.unwrapped))  # one seeded stream
    assert (draws >= space.low).all() and (draws <= space.high).all() and draws.std(axis=0).min() > 0.4
    assert not blind_actor("zero")(env.unwrapped).any()
    env.close()
    # A walker that does nothing falls and lies there: its return is far from both 0 and the 1000 of standing.
    returns, _ = true_state_episodes(blind_actor("zero"), settings, 1)
    assert 20 < returns[0] < 400
    with pytest.raises(ValueError, match="Valid: zero, random"):
        blind_actor("oracle")
