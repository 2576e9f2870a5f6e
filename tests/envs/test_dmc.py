import numpy as np
import pytest
from dm_control import suite

from lfs_lerobot.envs.configuration_envs import LfsDmcEnvConfig
from lfs_lerobot.envs.dmc import DMC_TASKS, DmcEnv, dmc_fps


@pytest.mark.parametrize("name", sorted(DMC_TASKS))
def test_task_table_matches_dm_control(name):
    spec = DMC_TASKS[name]
    env = suite.load(spec.domain, spec.task)
    assert env.control_timestep() == pytest.approx(spec.control_timestep)
    assert env.action_spec().shape == (spec.action_dim,)


def test_env_config_features_follow_cameras_and_image_size():
    cfg = LfsDmcEnvConfig(task="reacher_easy", cameras=["fixed"], image_size=48, action_repeat=2)
    assert cfg.fps == dmc_fps("reacher_easy", 2) == 25
    assert cfg.features["pixels/fixed"].shape == (48, 48, 3)
    assert cfg.features_map["pixels/fixed"] == "observation.images.fixed"
    assert cfg.features["action"].shape == (2,)


def test_reset_with_a_seed_is_reproducible_and_seeds_differ():
    env = DmcEnv("reacher_easy", cameras=["fixed"], image_size=32)
    first, _ = env.reset(seed=3)
    again, _ = env.reset(seed=3)
    other, _ = env.reset(seed=4)
    assert first["pixels"]["fixed"].shape == (32, 32, 3)
    assert first["pixels"]["fixed"].dtype == np.uint8
    np.testing.assert_array_equal(first["pixels"]["fixed"], again["pixels"]["fixed"])
    assert not np.array_equal(first["pixels"]["fixed"], other["pixels"]["fixed"])


def test_action_repeat_sums_rewards_over_the_repeated_control_steps():
    env = DmcEnv("reacher_easy", cameras=["fixed"], image_size=16, action_repeat=2)
    env.reset(seed=0)
    reference = suite.load("reacher", "easy")
    reference.task.random.seed(0)
    reference.reset()
    action = np.array([0.3, -0.2])
    total = 0.0
    for _ in range(5):
        _, reward, terminated, truncated, info = env.step(action)
        expected = sum(reference.step(action).reward for _ in range(2))
        assert reward == pytest.approx(expected)
        total += reward
        assert not terminated and not truncated and info["is_success"] is False
    np.testing.assert_allclose(env.physics.data.qpos, reference.physics.data.qpos)
