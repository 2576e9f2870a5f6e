"""The twin as LeRobot's `lfs_xarm_sim` env: registered, built the way LeRobot builds it."""

import gymnasium as gym
import numpy as np
import pytest
from lerobot.envs.configs import EnvConfig
from lerobot.envs.factory import make_env

import lerobot_policy_lfs  # noqa: F401


def test_env_config_is_registered_and_describes_the_robot_features():
    cfg = EnvConfig.get_choice_class("lfs_xarm_sim")(task="pick", image_size=32, episode_length=4)
    assert cfg.fps == 10
    assert cfg.features["action"].shape == (4,) and cfg.features["agent_pos"].shape == (4,)
    assert cfg.features_map == {"action": "action", "pixels/front": "observation.images.front",
                                "agent_pos": "observation.state"}
    assert cfg.recorded_settings()["robot"] == "xarm7_sim"
    with pytest.raises(ValueError, match="renders one camera, 'front'"):
        EnvConfig.get_choice_class("lfs_xarm_sim")(cameras=["wrist"])


def test_lerobot_make_env_builds_the_twin_env_with_its_features():
    cfg = EnvConfig.get_choice_class("lfs_xarm_sim")(task="reach", image_size=32, episode_length=4)
    env = make_env(cfg, n_envs=1, use_async_envs=False)["lfs_xarm_sim"][0]
    obs, _ = env.reset(seed=[3])
    assert obs["pixels"]["front"].shape == (1, 32, 32, 3) and obs["agent_pos"].shape == (1, 4)
    assert env.call("task_description")[0].startswith("Move the end-effector")
    for t in range(4):
        _, _, terminated, truncated, _ = env.step(np.zeros((1, 3), np.float32))
        assert not terminated[0] and bool(truncated[0]) == (t == 3)  # LeRobot's TimeLimit at episode_length
    env.close()


def test_success_is_the_detector_at_the_last_step_only():
    cfg = EnvConfig.get_choice_class("lfs_xarm_sim")(task="reach", image_size=32, episode_length=3)
    env = gym.make(cfg.gym_id, disable_env_checker=True, **cfg.gym_kwargs)
    env.reset(seed=0)
    twin = env.unwrapped.twin
    twin.world.goal = twin.world.ee_pos()  # at the goal all along
    flags = [env.step(np.zeros(3, np.float32)) for _ in range(3)]
    assert [f[4]["is_success"] for f in flags] == [False, False, True]
    assert [f[1] for f in flags] == [0.0, 0.0, 1.0]
    env.reset(seed=1)
    twin.world.goal = twin.world.ee_pos() + [0.0, 0.2, 0.0]
    assert not [env.step(np.zeros(3, np.float32)) for _ in range(3)][-1][4]["is_success"]
    env.close()
