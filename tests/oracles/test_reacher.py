import numpy as np

from lfs_lerobot.envs.dmc import DmcEnv
from lfs_lerobot.oracles import make_oracle
from lfs_lerobot.presets import load_preset


def episode_return(env, policy, seed, steps=100):
    env.reset(seed=seed)
    total = 0.0
    for _ in range(steps):
        total += env.step(policy())[1]
    return total


def test_reacher_oracle_is_clearly_better_than_random():
    env = DmcEnv("reacher_easy", cameras=["fixed"], image_size=16, action_repeat=2)
    oracle = make_oracle(load_preset("dataset", "dmc_reacher_easy")["oracle"])
    rng = np.random.default_rng(0)
    oracle_returns, random_returns = [], []
    for seed in range(3):
        env.reset(seed=seed)
        oracle.reset(env)
        oracle_returns.append(episode_return(env, lambda: oracle.act(env), seed))
        random_returns.append(episode_return(env, lambda: rng.uniform(-1, 1, 2), seed))
    # 100 policy steps = 200 control steps; the reward is 1 per control step inside the target.
    assert np.mean(oracle_returns) > 120
    assert np.mean(oracle_returns) > np.mean(random_returns) + 100


def test_unknown_oracle_kind_lists_the_valid_ones():
    import pytest

    with pytest.raises(ValueError, match="reacher_jacobian"):
        make_oracle({"kind": "nope"})
