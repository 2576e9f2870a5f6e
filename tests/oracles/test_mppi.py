"""The MPPI oracle: its objectives are dm_control's rewards, and it plans better than doing nothing."""

from __future__ import annotations

import numpy as np
import pytest

from lfs_lerobot.envs.dmc import DmcEnv
from lfs_lerobot.oracles import make_oracle
from lfs_lerobot.oracles.dmc_objectives import TASK_REWARDS
from lfs_lerobot.oracles.mppi import MppiOracle


@pytest.mark.parametrize("task", sorted(TASK_REWARDS))
def test_planner_scores_equal_the_rewards_dm_control_pays(task):
    env = DmcEnv(task, cameras=(), action_repeat=2)
    env.reset(seed=3)
    for _ in range(5):  # move away from the initial state (walker: touch the floor, finger: spin)
        env.step(env.action_space.sample())
    oracle = MppiOracle(task, samples=1, horizon=6)
    oracle.reset(env)
    plan = np.random.default_rng(0).uniform(-1, 1, (1, 6, env.action_space.shape[0]))
    predicted = oracle._scores(plan, env.physics.data.ptr)[0]
    paid = sum(env.step(action)[1] for action in plan[0])
    assert predicted == pytest.approx(paid, abs=1e-6)


def test_mppi_is_deterministic_and_beats_zero_actions():
    def run(oracle=None) -> tuple[float, list[np.ndarray]]:
        env = DmcEnv("walker_stand", cameras=(), action_repeat=2)
        env.reset(seed=0)
        if oracle:
            oracle.reset(env)
        total, actions = 0.0, []
        for _ in range(30):
            action = oracle.act(env) if oracle else np.zeros(6, np.float32)
            actions.append(action)
            total += env.step(action)[1]
        return total, actions

    spec = {"kind": "mppi", "task": "walker_stand", "samples": 16, "horizon": 8, "sigma": 0.4}
    planned, actions = run(make_oracle(spec))
    again, actions_again = run(make_oracle(spec))
    idle, _ = run()
    np.testing.assert_array_equal(actions, actions_again)
    assert planned == again
    assert planned > idle + 3  # 30 steps: standing up pays about 0.5 more per step than lying down


def test_smooth_noise_passes_through_its_knots():
    env = DmcEnv("cheetah_run", cameras=(), action_repeat=2)
    env.reset(seed=0)
    oracle = MppiOracle("cheetah_run", samples=4, horizon=21, knots=3)
    oracle.reset(env)
    noise = oracle._noise()
    assert noise.shape == (4, 21, 6)
    # Knots at decisions 0, 10 and 20; linear in between.
    np.testing.assert_allclose(noise[:, 5], (noise[:, 0] + noise[:, 10]) / 2, atol=1e-12)


def test_unknown_task_lists_the_planned_ones():
    with pytest.raises(ValueError, match="cheetah_run, walker_stand"):
        MppiOracle("humanoid_run")
