import mujoco
import numpy as np
import pytest

from lfs_lerobot.envs.dmc import DmcEnv
from lfs_lerobot.oracles.factory import make_oracle
from lfs_lerobot.oracles.reacher import joint_target
from lfs_lerobot.presets import load_preset


def episode_return(env, policy, seed, steps=100):
    env.reset(seed=seed)
    total = 0.0
    for _ in range(steps):
        total += env.step(policy())[1]
    return total


@pytest.mark.slow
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


def test_joint_target_puts_the_fingertip_on_the_target():
    env = DmcEnv("reacher_easy", cameras=(), action_repeat=2)
    physics = env.physics
    for seed in range(5):
        env.reset(seed=seed)
        physics.data.qpos[:] = joint_target(physics, physics.data.qpos.copy())
        mujoco.mj_forward(physics.model.ptr, physics.data.ptr)
        error = physics.named.data.geom_xpos["finger", :2] - physics.named.data.geom_xpos["target", :2]
        assert np.linalg.norm(error) < 1e-6


def test_reaches_targets_near_the_base():
    # Seeds whose targets lie close to the base, where a Jacobian-transpose PD on the fingertip
    # circled for hundreds of steps (returns 331-650); the reward is 1 per control step on target.
    env = DmcEnv("reacher_easy", cameras=(), action_repeat=2)
    oracle = make_oracle(load_preset("dataset", "dmc_reacher_easy")["oracle"])
    for seed in (1030, 1040, 1065):
        env.reset(seed=seed)
        oracle.reset(env)
        assert episode_return(env, lambda: oracle.act(env), seed, steps=500) > 950


def test_unknown_oracle_kind_lists_the_valid_ones():
    with pytest.raises(ValueError, match="reacher_ik"):
        make_oracle({"kind": "nope"})
