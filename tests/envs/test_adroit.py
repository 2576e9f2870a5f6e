import gc

import gymnasium as gym
import numpy as np
import pytest
from support import dapg_file

from lfs_lerobot.envs.adroit import ADROIT_TASKS, CONTROL_DT, AdroitEnv, adroit_fps
from lfs_lerobot.envs.configuration_envs import LfsAdroitEnvConfig
from lfs_lerobot.envs.factory import make_env, make_env_config


@pytest.mark.parametrize("name", sorted(ADROIT_TASKS))
def test_task_table_matches_gymnasium_robotics(name):
    spec = ADROIT_TASKS[name]
    env = AdroitEnv(name, cameras=[])
    assert env._env.dt == pytest.approx(CONTROL_DT)  # frame_skip x timestep
    assert env.model.opt.timestep * env._env.frame_skip == pytest.approx(CONTROL_DT)
    assert env.action_space.shape == (spec.hand_dofs,)
    obs, _ = env.reset(seed=0)
    assert env.state_vector().shape == (spec.state_dim,)
    np.testing.assert_array_equal(obs["agent_pos"], env.state_vector()[: spec.hand_dofs].astype(np.float32))
    assert len(env.state_names) == spec.hand_dofs


def test_env_config_features_and_defaults():
    cfg = LfsAdroitEnvConfig(task="relocate", image_size=48)
    assert cfg.fps == adroit_fps() == 100
    assert cfg.episode_length == 200 and cfg.cameras == ["fixed", "vil_camera"]
    assert cfg.features["pixels/vil_camera"].shape == (48, 48, 3)
    assert cfg.features_map["pixels/fixed"] == "observation.images.fixed"
    assert cfg.features["agent_pos"].shape == (30,) and cfg.features_map["agent_pos"] == "observation.state"
    assert cfg.features["action"].shape == (30,)
    assert LfsAdroitEnvConfig(task="pen").episode_length == 100
    assert cfg.recorded_settings()["episode_length"] == 200


def pen_env(**kwargs) -> gym.Env:
    return make_env(make_env_config({"type": "lfs_adroit", "task": "pen", "image_size": 32,
                                     "episode_length": 6, **kwargs}))


def test_short_pen_rollout_is_reproducible_with_a_seed():
    env = pen_env()
    assert env.metadata["render_fps"] == 100 and isinstance(env.unwrapped.task_description, str)

    def run(seed: int) -> list[dict]:
        obs, _ = env.reset(seed=seed)
        trace = [obs]
        for t in range(6):
            obs, _, terminated, truncated, info = env.step(np.full(24, 0.2 * np.sin(t), np.float32))
            trace.append(obs)
        assert truncated and not terminated  # the episode_length TimeLimit
        return trace

    first, again, other = run(3), run(3), run(4)
    for obs in first:
        assert set(obs["pixels"]) == {"fixed", "vil_camera"}
        assert all(img.shape == (32, 32, 3) and img.dtype == np.uint8 for img in obs["pixels"].values())
        assert obs["agent_pos"].shape == (24,) and obs["agent_pos"].dtype == np.float32
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a["agent_pos"], b["agent_pos"])
        for cam in a["pixels"]:
            np.testing.assert_array_equal(a["pixels"][cam], b["pixels"][cam])
    assert not np.array_equal(first[0]["pixels"]["fixed"], other[0]["pixels"]["fixed"])  # target differs
    assert not np.array_equal(first[0]["pixels"]["fixed"], first[0]["pixels"]["vil_camera"])
    assert np.array_equal(env.render(), other[-1]["pixels"]["fixed"])  # the latest frame


def test_frames_match_gymnasium_robotics_own_renderer():
    ours = AdroitEnv("pen", cameras=["vil_camera"], image_size=32)
    ours.reset(seed=1)
    ref = gym.make("AdroitHandPen-v1", render_mode="rgb_array", width=32, height=32,
                   camera_name="vil_camera").unwrapped
    ref.reset(seed=1)
    for _ in range(3):
        obs = ours.step(np.full(24, 0.5))[0]
        ref.step(np.full(24, 0.5))
    np.testing.assert_array_equal(obs["pixels"]["vil_camera"], ref.render())
    # gymnasium frees its MjrContext only on garbage collection, in whatever GL context is current
    # then, which breaks other renderers in the process: free it in its own context first.
    viewer = ref.mujoco_renderer.viewer
    viewer.make_context_current()
    viewer.con.free()
    ref.close()
    del ref, viewer
    gc.collect()
    np.testing.assert_array_equal(ours.render_cameras()["vil_camera"], obs["pixels"]["vil_camera"])
    ours.close()


def test_success_needs_more_than_the_threshold_of_goal_steps_and_then_stays(monkeypatch):
    env = AdroitEnv("pen", cameras=[])
    env.reset(seed=0)
    achieved = iter([True] * 21 + [False] * 3)

    def fake_step(action):
        return env.state_vector(), 0.0, False, False, {"success": next(achieved)}

    monkeypatch.setattr(env._env, "step", fake_step)
    flags = [env.step(np.zeros(24))[-1]["is_success"] for _ in range(24)]
    assert flags == [False] * 20 + [True] * 4  # 21 goal steps > 20, and it stays True
    env.reset(seed=0)
    assert env._goal_steps == 0


@pytest.mark.slow
def test_collecting_pen_offline_with_oracle_path_keeps_only_successful_episodes(tmp_path, monkeypatch):
    """`lerobot collect ... oracle_path=<file>` on an offline machine (nothing in the oracle cache)."""
    from lerobot.datasets import LeRobotDataset

    from lfs_lerobot.cli import main
    from lfs_lerobot.dataset_meta import read_metadata
    from lfs_lerobot.oracles.dapg_download import SHA256, cache_path

    oracle_file = dapg_file("pen")
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    root = tmp_path / "pen"
    # Seed 5 fails with the DAPG expert and seeds 6, 7 succeed, so slot 0 is retried with 5 + 2.
    # fast rendering: what is tested here is the oracle and the episodes kept, not the frames (a pen frame
    # in the default quality costs the software renderer several times as much)
    assert main(["collect", "dataset=adroit_pen", "episodes=2", "seed=5", "image_size=32", "workers=1",
                 "render_quality=fast", f"root={root}", f"oracle_path={oracle_file}"]) == 0
    assert not cache_path("pen").exists()  # the local copy was used where it is
    meta = read_metadata(root)
    assert [e["seed"] for e in meta["episodes"]] == [7, 6] and meta["success_rate"] == 1.0
    assert meta["oracle"]["kind"] == "dapg" and meta["oracle"]["sha256"] == SHA256["pen"]
    assert "path" not in meta["settings"]["oracle"]  # where the file lay is not a setting of the data
    ds = LeRobotDataset("lfs/adroit_pen", root=root, video_backend="pyav")
    assert ds.meta.fps == 100 and ds.meta.total_episodes == 2 and ds.meta.total_frames == 200
    state = ds.meta.features["observation.state"]
    assert state["shape"] == (24,) and state["names"][:2] == ["WRJ1", "WRJ0"]
    assert ds.meta.features["action"]["names"][:2] == ["A_WRJ1", "A_WRJ0"]
    item = ds[0]
    for cam in ("fixed", "vil_camera"):
        assert item[f"observation.images.{cam}"].shape == (3, 32, 32)
    env = make_env(make_env_config(meta["env"]))
    obs, _ = env.reset(seed=7)
    np.testing.assert_allclose(item["observation.state"].numpy(), obs["agent_pos"], atol=1e-6)
