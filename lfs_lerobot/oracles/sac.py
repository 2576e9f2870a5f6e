"""A state-based RL expert: soft actor-critic trained here on the simulator's true state.

For the DMControl tasks without an analytic controller, the oracle is a SAC policy trained on
`state_vector()` of the same env the dataset uses (same action repeat). Training runs once, on first
use, and the weights are cached under `$HF_LEROBOT_HOME/lfs/oracles/sac/` keyed by every setting
that shapes them, unless the package ships an actor trained with the same settings
(lfs_lerobot/oracles/shipped.py; `source: train` in the preset trains anyway); demonstrations use
the policy's deterministic (mean) action. Training checkpoints itself there (`*.training.pt`), so a
killed training resumes and a preset with more `steps` continues the shorter run. Hyper-parameters
are SAC's usual ones (Haarnoja et al. 2018). A policy, unlike a planner, is a function of the state,
so its demonstrations clone (docs/planner_oracles.md).
"""

from __future__ import annotations

import inspect
import math
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from lfs_lerobot.envs.factory import dmc_training_env
from lfs_lerobot.hashing import sha256_file
from lfs_lerobot.oracles.cache import cache_path, cached_weights, load_cached, save_atomically
from lfs_lerobot.oracles.shipped import shipped_actor
from lfs_lerobot.presets import PresetError


def _mlp(inputs: int, outputs: int, hidden: int = 256) -> nn.Sequential:
    return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                         nn.Linear(hidden, outputs))


class Actor(nn.Module):
    def __init__(self, state_dim: int, action_dim: int, hidden: int = 256):
        super().__init__()
        self.net = _mlp(state_dim, 2 * action_dim, hidden)

    def forward(self, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self.net(state).chunk(2, dim=-1)
        return mean, log_std.clamp(-5.0, 2.0)

    def sample(self, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self(state)
        normal = torch.distributions.Normal(mean, log_std.exp())
        raw = normal.rsample()
        action = torch.tanh(raw)
        log_prob = (normal.log_prob(raw) - torch.log(1 - action.pow(2) + 1e-6)).sum(-1)
        return action, log_prob

    def act(self, state: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return torch.tanh(self(torch.as_tensor(state, dtype=torch.float32)[None])[0])[0].numpy()


def train_sac(env, steps: int, seed: int, start_steps: int = 5000, batch_size: int = 256,
              gamma: float = 0.99, tau: float = 0.005, lr: float = 3e-4, hidden: int = 256,
              init_temperature: float = 1.0,
              checkpoint: Path | None = None, checkpoint_every: int = 20_000) -> Actor:
    """SAC with twin critics and a learned temperature (starting at `init_temperature`), one update
    per env step; `hidden` units in each of the networks' two hidden layers.

    With `checkpoint`, the whole trainer (networks, optimizers, replay buffer, random generators) is
    saved there at the first episode boundary after every `checkpoint_every` steps, and training
    starts from it when present: an interrupted run resumes, and a longer run (more `steps`, same
    other settings) continues a shorter one, with the same result as training uninterrupted.
    """
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    reset_seed = seed
    env.reset(seed=reset_seed)
    state = env.state_vector()
    state_dim, action_dim = len(state), env.action_space.shape[0]
    actor = Actor(state_dim, action_dim, hidden)
    critics = nn.ModuleList([_mlp(state_dim + action_dim, 1, hidden) for _ in range(2)])
    targets = nn.ModuleList([_mlp(state_dim + action_dim, 1, hidden) for _ in range(2)])
    targets.load_state_dict(critics.state_dict())
    log_alpha = torch.full((1,), math.log(init_temperature), requires_grad=True)
    optimizers = [torch.optim.Adam(m, lr=lr) for m in (actor.parameters(), critics.parameters(), [log_alpha])]
    buffer = {"s": np.zeros((steps, state_dim), np.float32), "a": np.zeros((steps, action_dim), np.float32),
              "r": np.zeros(steps, np.float32), "s2": np.zeros((steps, state_dim), np.float32),
              "done": np.zeros(steps, np.float32)}
    modules = {"actor": actor, "critics": critics, "targets": targets}
    first = 0
    if checkpoint is not None and checkpoint.is_file():
        first, reset_seed = _restore(torch.load(checkpoint, weights_only=True), modules, log_alpha,
                                     optimizers, buffer, rng)
        env.reset(seed=reset_seed)
        state = env.state_vector()
    saved_at, episode = first, 0.0
    bar = tqdm(range(first, steps), desc="training SAC oracle", unit="step", initial=first, total=steps)
    for t in bar:
        action = rng.uniform(-1, 1, action_dim) if t < start_steps else actor.sample(
            torch.as_tensor(state)[None])[0][0].detach().numpy()
        _, reward, terminated, truncated, _ = env.step(action)
        next_state = env.state_vector()
        for key, value in zip(("s", "a", "r", "s2", "done"), (state, action, reward, next_state, terminated),
                              strict=True):
            buffer[key][t] = value
        state, episode = next_state, episode + reward
        ended = terminated or truncated
        if ended:
            bar.set_postfix(episode_return=f"{episode:.0f}")
            reset_seed = int(rng.integers(2**31))
            env.reset(seed=reset_seed)
            state, episode = env.state_vector(), 0.0
        if t >= start_steps:
            batch = rng.integers(t + 1, size=batch_size)
            _update(actor, critics, targets, log_alpha, optimizers, buffer, batch, gamma, tau,
                    -float(action_dim))
        if ended and checkpoint is not None and t + 1 - saved_at >= checkpoint_every:
            save_atomically(_trainer_state(t + 1, reset_seed, modules, log_alpha, optimizers, buffer, rng),
                            checkpoint)
            saved_at = t + 1
    return actor.eval()


def trainer_hyperparameters(trainer: dict[str, Any] | None = None) -> dict[str, Any]:
    """train_sac's hyper-parameters: its defaults with a preset's `trainer:` values, kept beside shipped
    actors. A key that is not one of them is refused, naming the valid ones."""
    defaults = {name: parameter.default for name, parameter in inspect.signature(train_sac).parameters.items()
                if parameter.default is not inspect.Parameter.empty and not name.startswith("checkpoint")}
    unknown = sorted(set(trainer or {}) - set(defaults))
    if unknown:
        raise PresetError(f"oracle trainer: {', '.join(unknown)} is not a SAC hyper-parameter; valid: "
                         f"{', '.join(defaults)}.")
    try:
        return {**defaults, **{k: type(defaults[k])(v) for k, v in (trainer or {}).items()}}
    except (TypeError, ValueError):
        raise PresetError(f"oracle trainer: {trainer} has a value of the wrong type; the defaults: "
                          f"{defaults}.") from None


def _trainer_state(next_step, reset_seed, modules, log_alpha, optimizers, buffer, rng) -> dict[str, Any]:
    return {"next_step": next_step, "reset_seed": reset_seed,
            **{name: module.state_dict() for name, module in modules.items()},
            "log_alpha": log_alpha.detach().clone(), "optimizers": [o.state_dict() for o in optimizers],
            "buffer": {k: torch.from_numpy(v[:next_step].copy()) for k, v in buffer.items()},
            "numpy_rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state()}


def _restore(saved, modules, log_alpha, optimizers, buffer, rng) -> tuple[int, int]:
    """Loads a `_trainer_state` in place; returns (next step, the seed of the episode it starts)."""
    for name, module in modules.items():
        module.load_state_dict(saved[name])
    with torch.no_grad():
        log_alpha.copy_(saved["log_alpha"])
    for optimizer, state in zip(optimizers, saved["optimizers"], strict=True):
        optimizer.load_state_dict(state)
    for key, values in saved["buffer"].items():
        buffer[key][: len(values)] = values.numpy()
    rng.bit_generator.state = saved["numpy_rng"]
    torch.set_rng_state(saved["torch_rng"])
    return saved["next_step"], saved["reset_seed"]


def _update(actor, critics, targets, log_alpha, optimizers, buffer, index, gamma, tau, target_entropy):
    s, a, r, s2, done = (torch.as_tensor(buffer[k][index]) for k in ("s", "a", "r", "s2", "done"))
    alpha = log_alpha.exp().detach()
    with torch.no_grad():
        a2, log_p2 = actor.sample(s2)
        q2 = torch.min(*[q(torch.cat([s2, a2], -1)).squeeze(-1) for q in targets])
        backup = r + gamma * (1 - done) * (q2 - alpha * log_p2)
    critic_loss = sum(((q(torch.cat([s, a], -1)).squeeze(-1) - backup) ** 2).mean() for q in critics)
    actor_opt, critic_opt, alpha_opt = optimizers
    critic_opt.zero_grad()
    critic_loss.backward()
    critic_opt.step()
    new_a, log_p = actor.sample(s)
    q_new = torch.min(*[q(torch.cat([s, new_a], -1)).squeeze(-1) for q in critics])
    actor_loss = (alpha * log_p - q_new).mean()
    actor_opt.zero_grad()
    actor_loss.backward()
    actor_opt.step()
    alpha_loss = -(log_alpha * (log_p.detach() + target_entropy)).mean()
    alpha_opt.zero_grad()
    alpha_loss.backward()
    alpha_opt.step()
    with torch.no_grad():
        for target, critic in zip(targets.parameters(), critics.parameters(), strict=True):
            target.lerp_(critic, tau)


class SacOracle:
    version = "1"

    def __init__(self, task: str, steps: int = 100_000, seed: int = 0, action_repeat: int = 2,
                 episode_length: int = 500, source: str = "shipped", trainer: dict[str, Any] | None = None):
        if source not in ("shipped", "train"):
            raise PresetError(f"oracle source must be 'shipped' or 'train', not {source!r}.")
        self.task, self.steps, self.seed = task, int(steps), int(seed)
        # train_sac's hyper-parameters where a preset's differ from its defaults (`trainer:`)
        defaults = trainer_hyperparameters()
        self.trainer = {k: v for k, v in sorted(trainer_hyperparameters(trainer).items()) if v != defaults[k]}
        self.action_repeat, self.episode_length = int(action_repeat), int(episode_length)
        shipped = shipped_actor(self.settings()) if source == "shipped" else None
        self.source = "shipped" if shipped is not None else "train"
        self.path = shipped or self._cached_or_trained()
        self.sha256 = sha256_file(self.path)
        saved = load_cached(self.path)
        self.actor = Actor(saved["state_dim"], saved["action_dim"], saved["actor"]["net.0.weight"].shape[0])
        self.actor.load_state_dict(saved["actor"])
        self.actor.eval()

    def settings(self) -> dict[str, Any]:
        """What shapes the weights: their cache key, and what a shipped actor must have been trained with
        (`trainer` only where it differs from train_sac's defaults, so earlier keys stay)."""
        settings = {"task": self.task, "steps": self.steps, "seed": self.seed,
                    "action_repeat": self.action_repeat, "episode_length": self.episode_length,
                    "version": self.version}
        return {**settings, "trainer": self.trainer} if self.trainer else settings

    def _cached_or_trained(self) -> Path:
        def train() -> dict[str, Any]:
            env = dmc_training_env(self.task, self.action_repeat, self.episode_length)
            actor = train_sac(env, self.steps, self.seed, **self.trainer, checkpoint=self.checkpoint_path())
            return {"actor": actor.state_dict(), "state_dim": actor.net[0].in_features,
                    "action_dim": actor.net[-1].out_features // 2}

        return cached_weights("sac", self.settings(), train)

    def checkpoint_path(self) -> Path | None:
        """The trainer's checkpoint, shared by every `steps` (a longer run continues a shorter one).

        None when it is already further than `steps`: training from scratch leaves it intact."""
        settings = {k: v for k, v in self.settings().items() if k != "steps"}
        path = cache_path("sac", settings, suffix=".training.pt")
        if path.is_file() and torch.load(path, weights_only=True, mmap=True)["next_step"] > self.steps:
            return None
        return path

    def describe(self) -> dict[str, Any]:
        return {"kind": "sac", **self.settings(), "sha256": self.sha256, "source": self.source}

    def reset(self, env) -> None:
        pass

    def act(self, env) -> np.ndarray:
        return self.actor.act(env.state_vector()).astype(np.float32)
