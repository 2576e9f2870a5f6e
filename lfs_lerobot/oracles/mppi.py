"""MPPI on the simulator's true state: a planning oracle for DMControl tasks.

Every decision samples `samples` open-loop control sequences around a warm-started nominal,
rolls them out from the live MuJoCo state with `mujoco.rollout`, scores them with the task's
reward (lfs_lerobot/oracles/dmc_objectives.py), and executes the first control of the
reward-weighted mean. Noise is drawn at `knots` points and linearly interpolated (smooth,
low-frequency actions, which also makes the demonstrations easier to clone); `knots: 0` is
white noise. Deterministic: the noise generator is reseeded from `seed` at every episode start.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from mujoco import rollout

from lfs_lerobot.oracles.dmc_objectives import Rollouts, objective

_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


class MppiOracle:
    version = "1"

    def __init__(self, task: str, samples: int = 64, horizon: int = 20, sigma: float = 0.4,
                 knots: int = 0, temperature: float = 0.1, shaping: float = 0.0, threads: int = 1,
                 seed: int = 0):
        self.task, self.samples, self.horizon = task, int(samples), int(horizon)
        self.sigma, self.knots, self.temperature = float(sigma), int(knots), float(temperature)
        self.shaping, self.threads, self.seed = float(shaping), int(threads), int(seed)
        self._objective = objective(task, self.shaping)
        self._rollout = rollout.Rollout(nthread=self.threads)

    def describe(self) -> dict[str, Any]:
        return {"kind": "mppi", "version": self.version, "task": self.task, "samples": self.samples,
                "horizon": self.horizon, "sigma": self.sigma, "knots": self.knots,
                "temperature": self.temperature, "shaping": self.shaping, "seed": self.seed,
                "sha256": None}

    def reset(self, env) -> None:
        physics = env.physics
        self._model = physics.model.ptr  # the episode's own model: per-episode randomization included
        self._datas = [mujoco.MjData(self._model) for _ in range(self.threads)]
        self._substeps = env.physics_steps_per_action  # control steps per action x physics steps each
        self._control_substeps = env.physics_steps_per_control
        self._low = self._model.actuator_ctrlrange[:, 0].copy()
        self._high = self._model.actuator_ctrlrange[:, 1].copy()
        self._nominal = np.zeros((self.horizon, self._model.nu))
        self._rng = np.random.default_rng(self.seed)
        self._sensor_slices = {
            self._model.sensor(i).name: slice(self._model.sensor_adr[i],
                                              self._model.sensor_adr[i] + self._model.sensor_dim[i])
            for i in range(self._model.nsensor)
        }
        self._state = np.empty(mujoco.mj_stateSize(self._model, _SPEC))

    def _noise(self) -> np.ndarray:
        shape = (self.samples, self.horizon, self._model.nu)
        if self.knots <= 1:
            return self._rng.normal(0.0, self.sigma, shape)
        at_knots = self._rng.normal(0.0, self.sigma, (self.samples, self.knots, self._model.nu))
        x_knots, x = np.linspace(0, 1, self.knots), np.linspace(0, 1, self.horizon)
        lo = np.clip(np.searchsorted(x_knots, x, side="right") - 1, 0, self.knots - 2)
        w = ((x - x_knots[lo]) / (x_knots[lo + 1] - x_knots[lo]))[None, :, None]
        return (1 - w) * at_knots[:, lo] + w * at_knots[:, lo + 1]

    def _scores(self, plans: np.ndarray, data: mujoco.MjData) -> np.ndarray:
        mujoco.mj_getState(self._model, data, self._state, _SPEC)
        controls = np.repeat(plans, self._substeps, axis=1)
        # One extra physics step: rollout sensors are recorded before each step.
        controls = np.concatenate([controls, controls[:, -1:]], axis=1)
        states, sensordata = self._rollout.rollout(
            self._model, self._datas, self._state[None], controls,
            initial_warmstart=data.qacc_warmstart[None])
        ends = np.arange(self._control_substeps - 1, controls.shape[1] - 1, self._control_substeps)
        nq, nv = self._model.nq, self._model.nv
        sampled = states[:, ends]
        rollouts = Rollouts(qpos=sampled[..., 1 : 1 + nq], qvel=sampled[..., 1 + nq : 1 + nq + nv],
                            sensors={k: sensordata[:, ends + 1, s] for k, s in self._sensor_slices.items()})
        return self._objective(rollouts).sum(axis=1)

    def act(self, env) -> np.ndarray:
        noise = self._noise()
        noise[0] = 0.0  # the nominal itself is always a candidate
        plans = np.clip(self._nominal[None] + noise, self._low, self._high)
        scores = self._scores(plans, env.physics.data.ptr)
        spread = max(float(scores.std()), 1e-8)
        weights = np.exp((scores - scores.max()) / (self.temperature * spread))
        plan = np.tensordot(weights / weights.sum(), plans, axes=1)
        self._nominal = np.concatenate([plan[1:], plan[-1:]])  # warm start, shifted one decision
        return plan[0].astype(np.float32)
