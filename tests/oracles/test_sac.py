"""The SAC oracle: trained once, cached by its settings, loaded with weights_only, deterministic."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lfs_lerobot.envs.dmc import DmcEnv
from lfs_lerobot.envs.factory import dmc_training_env
from lfs_lerobot.oracles.factory import make_oracle
from lfs_lerobot.oracles.sac import train_sac

SPEC = {"kind": "sac", "task": "reacher_easy", "steps": 300, "seed": 0, "episode_length": 50}


@pytest.fixture
def lerobot_home(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))
    return tmp_path


def test_first_use_trains_and_caches_then_reuses(lerobot_home, monkeypatch):
    oracle = make_oracle(SPEC)
    assert oracle.path.parent == lerobot_home / "lfs" / "oracles" / "sac"
    assert oracle.describe()["sha256"] == oracle.sha256 and oracle.describe()["steps"] == 300

    def no_training(*args, **kwargs):
        raise AssertionError("a cached oracle must not be trained again")

    monkeypatch.setattr("lfs_lerobot.oracles.sac.train_sac", no_training)
    again = make_oracle(SPEC)
    assert again.sha256 == oracle.sha256
    other = {**SPEC, "seed": 1}
    monkeypatch.undo()
    monkeypatch.setenv("HF_LEROBOT_HOME", str(lerobot_home))
    assert make_oracle(other).path != oracle.path  # any setting change is another cache entry


def test_acts_with_the_tanh_of_the_cached_actors_mean_deterministically(lerobot_home):
    """The action is tanh(mean) of the actor stored in the cache file, written out here in numpy from
    the file's own tensors (ReLU MLP, 256-256, outputs mean then log-std)."""
    oracle = make_oracle(SPEC)
    weights = {k: v.double().numpy() for k, v in torch.load(oracle.path, weights_only=True)["actor"].items()}
    env = DmcEnv("reacher_easy", cameras=())
    env.reset(seed=4)
    for _ in range(3):
        state = env.state_vector().astype(np.float64)
        h = np.maximum(weights["net.0.weight"] @ state + weights["net.0.bias"], 0)
        h = np.maximum(weights["net.2.weight"] @ h + weights["net.2.bias"], 0)
        mean = (weights["net.4.weight"] @ h + weights["net.4.bias"])[:2]
        action = oracle.act(env)
        assert action.dtype == np.float32
        np.testing.assert_allclose(action, np.tanh(mean), atol=1e-5)
        np.testing.assert_array_equal(action, oracle.act(env))  # deterministic: no sampling
        env.step(action)


def test_training_is_reproducible_from_its_seed():
    def train(seed: int) -> dict[str, torch.Tensor]:
        env = dmc_training_env("reacher_easy", action_repeat=2, episode_length=20)
        return train_sac(env, steps=120, seed=seed, start_steps=60, batch_size=32).state_dict()

    first, second, other = train(0), train(0), train(1)
    assert all(torch.equal(first[k], second[k]) for k in first)
    assert not all(torch.equal(first[k], other[k]) for k in first)


class KilledAt:
    """The training env, raising at its `at`-th step: a training killed mid-episode."""

    def __init__(self, env, at: int):
        self.env, self.at, self.steps = env, at, 0

    def __getattr__(self, name):
        return getattr(self.env, name)

    def step(self, action):
        self.steps += 1
        if self.steps == self.at:
            raise KeyboardInterrupt
        return self.env.step(action)


@pytest.mark.slow
def test_a_killed_or_extended_training_gives_the_uninterrupted_result(tmp_path):
    settings = {"steps": 120, "seed": 0, "start_steps": 30, "batch_size": 16, "checkpoint_every": 40}

    def env(killed_at: int | None = None):
        env = dmc_training_env("reacher_easy", action_repeat=2, episode_length=20)
        return env if killed_at is None else KilledAt(env, killed_at)

    straight = train_sac(env(), **settings).state_dict()
    checkpoint = tmp_path / "trainer.pt"
    with pytest.raises(KeyboardInterrupt):
        train_sac(env(killed_at=70), **settings, checkpoint=checkpoint)  # after the checkpoint at 40
    assert torch.load(checkpoint, weights_only=True)["next_step"] == 40
    resumed = train_sac(env(), **settings, checkpoint=checkpoint).state_dict()
    assert all(torch.equal(straight[k], resumed[k]) for k in straight)

    longer = {**settings, "steps": 160}
    extended = train_sac(env(), **longer, checkpoint=checkpoint).state_dict()  # continues from 120
    assert torch.load(checkpoint, weights_only=True)["next_step"] == 160
    from_scratch = train_sac(env(), **longer).state_dict()
    assert all(torch.equal(from_scratch[k], extended[k]) for k in from_scratch)


@pytest.mark.slow
def test_a_checkpoint_further_than_the_preset_is_left_alone(lerobot_home):
    oracle = make_oracle(SPEC)  # 300 steps
    checkpoint = oracle.checkpoint_path()
    assert checkpoint.name.endswith(".training.pt")
    env = dmc_training_env("reacher_easy", action_repeat=2, episode_length=50)
    train_sac(env, steps=400, seed=0, start_steps=100, batch_size=16, checkpoint=checkpoint,
              checkpoint_every=100)
    assert torch.load(checkpoint, weights_only=True)["next_step"] == 400
    assert oracle.checkpoint_path() is None  # a 300-step training would start from scratch
    assert make_oracle({**SPEC, "steps": 500}).checkpoint_path() == checkpoint  # a longer one continues


def test_a_presets_trainer_settings_reach_the_trainer_and_key_the_cache(lerobot_home):
    """`trainer:` in the oracle preset: the layers' width and the starting temperature train_sac uses
    (read back from the weights and the trainer's checkpoint), a cache entry of its own, and nothing
    added to the settings of a preset without it (the shipped actors' keys stay)."""
    from lfs_lerobot.presets import PresetError

    wide = make_oracle({**SPEC, "trainer": {"hidden": 32, "init_temperature": 0.1}})
    plain = make_oracle(SPEC)
    assert torch.load(wide.path, weights_only=True)["actor"]["net.0.weight"].shape[0] == 32
    assert torch.load(plain.path, weights_only=True)["actor"]["net.0.weight"].shape[0] == 256
    assert wide.path != plain.path and "trainer" not in plain.settings()
    assert wide.settings()["trainer"] == {"hidden": 32, "init_temperature": 0.1}
    assert make_oracle({**SPEC, "trainer": {"lr": 3e-4}}).settings() == plain.settings()  # a default
    checkpoint = lerobot_home / "trainer.pt"  # two steps, no update yet: the temperature as it starts
    train_sac(dmc_training_env("reacher_easy", 1, 2), 2, 0, start_steps=2, init_temperature=0.1,
              checkpoint=checkpoint, checkpoint_every=1)
    assert torch.load(checkpoint, weights_only=True)["log_alpha"].exp().item() == pytest.approx(0.1)
    with pytest.raises(PresetError, match="hiden is not a SAC hyper-parameter; valid: .*hidden"):
        make_oracle({**SPEC, "trainer": {"hiden": 32}})
    with pytest.raises(PresetError, match="wrong type"):
        make_oracle({**SPEC, "trainer": {"hidden": "wide"}})
