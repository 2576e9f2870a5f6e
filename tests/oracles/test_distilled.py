"""DAgger distillation: round 0 is the teacher, the student imitates it, trained once and cached."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lfs_lerobot.envs.dmc import DmcEnv
from lfs_lerobot.oracles import make_oracle
from lfs_lerobot.oracles.cache import training_env
from lfs_lerobot.oracles.distilled import FIRST_SEED, dagger

TEACHER = {"kind": "reacher_ik"}
SPEC = {"kind": "distilled", "task": "reacher_easy", "teacher": TEACHER, "iterations": 2,
        "episodes_per_iteration": 1, "bc_steps": 100, "episode_length": 30}


@pytest.fixture
def lerobot_home(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))
    return tmp_path


def teacher_return(seed: int, steps: int) -> float:
    env, teacher = DmcEnv("reacher_easy", cameras=()), make_oracle(TEACHER)
    env.reset(seed=seed)
    teacher.reset(env)
    return sum(env.step(teacher.act(env))[1] for _ in range(steps))


def test_round_zero_rolls_out_the_teacher_and_the_student_imitates_it():
    env = training_env("reacher_easy", action_repeat=2, episode_length=60)
    student, history = dagger(env, make_oracle(TEACHER), iterations=3, episodes_per_iteration=1,
                              bc_steps=400, seed=0)
    assert len(history) == 3
    assert history[0] == pytest.approx(teacher_return(FIRST_SEED, 60))
    # along the teacher's own round-0 trajectory, the student's actions are close to the teacher's
    probe, teacher = DmcEnv("reacher_easy", cameras=()), make_oracle(TEACHER)
    errors, spread = [], []
    probe.reset(seed=FIRST_SEED)
    teacher.reset(probe)
    for _ in range(60):
        label = teacher.act(probe)
        errors.append(np.sum((student.act(probe.state_vector()) - label) ** 2))
        spread.append(label)
        probe.step(label)
    assert np.mean(errors) < 0.5 * np.sum(np.var(spread, axis=0))


def test_trained_once_cached_and_deterministic(lerobot_home, monkeypatch):
    oracle = make_oracle(SPEC)
    assert oracle.path.parent == lerobot_home / "lfs" / "oracles" / "distilled"
    described = oracle.describe()
    assert described["teacher"] == TEACHER and len(described["round_returns"]) == 2
    assert described["sha256"] == oracle.sha256

    def no_training(*args, **kwargs):
        raise AssertionError("a cached oracle must not be trained again")

    monkeypatch.setattr("lfs_lerobot.oracles.distilled.dagger", no_training)
    again = make_oracle(SPEC)
    env = DmcEnv("reacher_easy", cameras=())
    env.reset(seed=7)
    np.testing.assert_array_equal(oracle.act(env), again.act(env))
    assert all(torch.equal(a, b) for a, b in zip(oracle.policy.state_dict().values(),
                                                  again.policy.state_dict().values(), strict=True))
