"""A planner distilled into a state policy by DAgger (Ross et al. 2011): cloneable demonstrations.

A planner's action depends on its sampled plans and warm start, not on the state alone, so its own
demonstrations clone badly (cheetah-run MPPI: 10-15% of its return from the state). Here the
teacher (any oracle preset, e.g. MPPI) labels every state the student visits: iteration 0 rolls
out the teacher, later iterations roll out the latest student, and the student (the learnability
check's state MLP) is refit on all labels so far. The final student is the oracle: a deterministic
function of the true state. Trained once, on first use, and cached like SAC (oracles/cache.py).
Measured here, 8 rounds of 2 episodes of MPPI were not enough: the students stalled near a return
of 100 on cheetah-run and walker-walk, so no preset uses this kind yet.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from lfs_lerobot.oracles.cache import cached_weights, sha256_of, training_env
from lfs_lerobot.oracles.learnability import StatePolicy, train_state_policy

FIRST_SEED = 100_000  # training scenes: apart from collection (0..) and evaluation (1000..) seeds


def dagger(env, teacher, iterations: int, episodes_per_iteration: int, bc_steps: int,
           seed: int) -> tuple[StatePolicy, list[float]]:
    """The student after `iterations` rounds, and the mean return of each round's rollouts."""
    states: list[np.ndarray] = []
    labels: list[np.ndarray] = []
    student, history = None, []
    bar = tqdm(total=iterations * episodes_per_iteration, desc="distilling oracle (DAgger)", unit="episode")
    for iteration in range(iterations):
        returns = []
        for episode in range(episodes_per_iteration):
            env.reset(seed=FIRST_SEED + seed * 10_000 + iteration * episodes_per_iteration + episode)
            sim = env.unwrapped
            teacher.reset(sim)
            total, done = 0.0, False
            while not done:
                state = sim.state_vector()
                label = teacher.act(sim)
                states.append(state)
                labels.append(label)
                action = label if student is None else student.act(state)
                _, reward, terminated, truncated, _ = env.step(action)
                total, done = total + reward, terminated or truncated
            returns.append(total)
            bar.update(1)
        history.append(float(np.mean(returns)))
        who = "teacher" if iteration == 0 else "student"
        bar.set_postfix({"round": iteration, f"{who}_return": f"{history[-1]:.0f}"})
        student = train_state_policy(np.asarray(states, np.float32), np.asarray(labels, np.float32),
                                     steps=bc_steps, seed=seed)
    bar.close()
    return student, history


class DistilledOracle:
    version = "1"

    def __init__(self, task: str, teacher: dict[str, Any], iterations: int = 8,
                 episodes_per_iteration: int = 2, bc_steps: int = 3000, seed: int = 0,
                 action_repeat: int = 2, episode_length: int = 500):
        self.task, self.teacher = task, dict(teacher)
        self.iterations, self.episodes_per_iteration = int(iterations), int(episodes_per_iteration)
        self.bc_steps, self.seed = int(bc_steps), int(seed)
        self.action_repeat, self.episode_length = int(action_repeat), int(episode_length)
        self.path = cached_weights("distilled", self.settings(), self._train)
        self.sha256 = sha256_of(self.path)
        saved = torch.load(self.path, weights_only=True)
        self.policy = StatePolicy(np.zeros((2, saved["state_dim"]), np.float32), saved["action_dim"])
        self.policy.load_state_dict(saved["policy"])
        self.policy.eval()
        self.history = saved["history"]

    def settings(self) -> dict[str, Any]:
        return {"task": self.task, "teacher": self.teacher, "iterations": self.iterations,
                "episodes_per_iteration": self.episodes_per_iteration, "bc_steps": self.bc_steps,
                "seed": self.seed, "action_repeat": self.action_repeat,
                "episode_length": self.episode_length, "version": self.version}

    def _train(self) -> dict[str, Any]:
        from lfs_lerobot.oracles import make_oracle

        env = training_env(self.task, self.action_repeat, self.episode_length)
        student, history = dagger(env, make_oracle(self.teacher), self.iterations,
                                  self.episodes_per_iteration, self.bc_steps, self.seed)
        return {"policy": student.state_dict(), "state_dim": student.net[0].in_features,
                "action_dim": student.net[-2].out_features, "history": history}

    def describe(self) -> dict[str, Any]:
        return {"kind": "distilled", **self.settings(), "round_returns": self.history, "sha256": self.sha256}

    def reset(self, env) -> None:
        pass

    def act(self, env) -> np.ndarray:
        return self.policy.act(env.state_vector()).astype(np.float32)
