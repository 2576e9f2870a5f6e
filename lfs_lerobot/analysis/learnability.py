"""Are an oracle's demonstrations learnable? Behaviour-clone them from the true state and compare.

A small MLP is trained by MSE on (`observation.environment_state`, `action`) pairs of a collected
dataset and run closed-loop in the dataset's own env on the true state (no rendering). A planner's
noisy actions can make demos hard to clone; the project asks for at least 80% of the oracle's
return (or success rate) before the demos are used for visual BC.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from lerobot.datasets import LeRobotDataset
from torch import nn
from tqdm import tqdm

from lfs_lerobot.dataset_meta import read_metadata
from lfs_lerobot.envs.factory import make_state_env
from lfs_lerobot.oracles.factory import make_oracle
from lfs_lerobot.protocol import FIRST_EVAL_SEED

ENV_STATE = "observation.environment_state"
BC_STEPS = 10_000  # fewer under-fit the SAC demos (docs/oracles.md)


@dataclass
class StateBcResult:
    oracle_return: float
    oracle_success: float
    bc_return: float
    bc_success: float
    episodes: int
    train_samples: int
    demo_return: float  # the demos' own mean (perturbed rollouts when collected with action_noise)

    @property
    def return_ratio(self) -> float:
        return self.bc_return / self.oracle_return if self.oracle_return else float("nan")


def load_state_action(root: Path) -> tuple[np.ndarray, np.ndarray]:
    """(states, actions) of every frame, read from the dataset's parquet files (no video decoding)."""
    dataset = LeRobotDataset("lfs/state_bc", root=root)
    if ENV_STATE not in dataset.meta.features:
        raise ValueError(f"{root} has no {ENV_STATE} feature: collect it again with this version of "
                         "`lerobot collect` (older datasets did not record the simulator state).")
    columns = dataset.hf_dataset.with_format("numpy")
    return np.stack(columns[ENV_STATE]).astype(np.float32), np.stack(columns["action"]).astype(np.float32)


class StatePolicy(nn.Module):
    def __init__(self, states: np.ndarray, action_dim: int, hidden: int = 256):
        super().__init__()
        self.register_buffer("mean", torch.as_tensor(states.mean(0)))
        self.register_buffer("std", torch.as_tensor(states.std(0) + 1e-6))
        self.net = nn.Sequential(nn.Linear(states.shape[1], hidden), nn.ReLU(), nn.Linear(hidden, hidden),
                                 nn.ReLU(), nn.Linear(hidden, action_dim), nn.Tanh())

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        return self.net((states - self.mean) / self.std)

    def act(self, state: np.ndarray) -> np.ndarray:
        """The action for one state, as the simulator hands it (any float dtype)."""
        with torch.no_grad():
            return self(torch.as_tensor(state, dtype=torch.float32)[None])[0].numpy()


def train_state_policy(states: np.ndarray, actions: np.ndarray, steps: int = BC_STEPS, batch_size: int = 256,
                       lr: float = 1e-3, seed: int = 0) -> StatePolicy:
    torch.manual_seed(seed)
    policy = StatePolicy(states, actions.shape[1])
    optimizer = torch.optim.Adam(policy.parameters(), lr=lr)
    x, y = torch.as_tensor(states), torch.as_tensor(actions)
    generator = torch.Generator().manual_seed(seed)
    for _ in tqdm(range(steps), desc="state BC", unit="step", leave=False):
        index = torch.randint(len(x), (batch_size,), generator=generator)
        loss = nn.functional.mse_loss(policy(x[index]), y[index])
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return policy.eval()


def true_state_episodes(act, env_settings: dict, episodes: int, first_seed: int = FIRST_EVAL_SEED,
                        reset=None) -> tuple[list[float], list[bool]]:
    """Per-episode return and success of `act(sim) -> action` on seeds first_seed.., no rendering."""
    env = make_state_env(env_settings)
    returns, successes = [], []
    for i in tqdm(range(episodes), desc="closed-loop episodes", unit="episode", leave=False):
        env.reset(seed=first_seed + i)
        if reset is not None:
            reset(env.unwrapped)
        total, success, done = 0.0, False, False
        while not done:
            _, reward, terminated, truncated, info = env.step(act(env.unwrapped))
            total += reward
            success |= bool(info.get("is_success", False))
            done = terminated or truncated
        returns.append(float(total))
        successes.append(success)
    env.close()
    return returns, successes


BLIND_ACTORS = ("zero", "random")


def blind_actor(kind: str, seed: int = 0):
    """`act(sim)` of an actor that ignores the state and the images: all-zero actions ("zero") or
    uniform in the action space ("random", one stream seeded by `seed`). Its return is a task's floor,
    the figure to read a collapsed policy's return against."""
    if kind not in BLIND_ACTORS:
        raise ValueError(f"Unknown blind actor '{kind}'. Valid: {', '.join(BLIND_ACTORS)}.")
    rng = np.random.default_rng(seed)

    def act(sim) -> np.ndarray:
        space = sim.action_space
        if kind == "zero":
            return np.zeros(space.shape, dtype=space.dtype)
        return rng.uniform(space.low, space.high).astype(space.dtype)

    return act


def evaluate_on_true_state(act, env_settings: dict, episodes: int, first_seed: int = FIRST_EVAL_SEED,
                           reset=None) -> tuple[float, float]:
    """Mean return and success rate of `act(sim) -> action` over `episodes` seeds, no rendering."""
    returns, successes = true_state_episodes(act, env_settings, episodes, first_seed, reset)
    return float(np.mean(returns)), float(np.mean(successes))


def evaluate_state_policy(policy: StatePolicy, env_settings: dict, episodes: int,
                          first_seed: int = FIRST_EVAL_SEED) -> tuple[float, float]:
    return evaluate_on_true_state(lambda sim: policy.act(sim.state_vector()), env_settings, episodes,
                                  first_seed)


def state_bc_check(root: Path, episodes: int = 10, steps: int = BC_STEPS, seed: int = 0) -> StateBcResult:
    """Clone the dataset's demos from the true state; compare with the oracle.

    The oracle's figure is its demos' mean, unless the demos were perturbed (`action_noise`, DART)
    or filtered (`keep_only_successful`): they then do not measure the oracle, so the oracle itself
    runs on the clone's seeds.
    """
    metadata = read_metadata(root)
    if metadata is None:
        raise ValueError(f"{root} is not a dataset made by `lerobot collect`.")
    states, actions = load_state_action(root)
    policy = train_state_policy(states, actions, steps=steps, seed=seed)
    bc_return, bc_success = evaluate_state_policy(policy, metadata["env"], episodes)
    oracle_return, oracle_success = metadata["mean_return"], metadata["success_rate"]
    if metadata.get("action_noise", 0.0) > 0 or metadata["keep_only_successful"]:
        oracle = make_oracle(metadata["settings"]["oracle"])
        oracle_return, oracle_success = evaluate_on_true_state(oracle.act, metadata["env"], episodes,
                                                               reset=oracle.reset)
    return StateBcResult(oracle_return, oracle_success, bc_return, bc_success, episodes, len(states),
                         demo_return=metadata["mean_return"])
