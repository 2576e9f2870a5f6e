"""The DAPG expert policies for Adroit pen / relocate (Rajeswaran et al. 2018, aravindr93/hand_dapg).

The published file (dapg_download.py) is decoded without running any of its code (dapg_unpickler.py);
the oracle acts with the network's deterministic mean, clipped to [-1, 1].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfs_lerobot.oracles.dapg_download import policy_url, resolve_policy_file
from lfs_lerobot.oracles.dapg_unpickler import load_policy_file


class DapgOracle:
    """The state-based DAPG expert, acting on the env's privileged state vector."""

    version = "1"

    def __init__(self, task: str = "pen", path: str | None = None):
        self.task = task
        self.path, self.sha256 = resolve_policy_file(task, path)
        self.network = load_policy_file(self.path)

    def describe(self) -> dict[str, Any]:
        return {"kind": "dapg", "version": self.version, "task": self.task, "sha256": self.sha256,
                "source": policy_url(self.task), "action": "deterministic mean, clipped to [-1, 1]"}

    def reset(self, env) -> None:
        if getattr(env, "task_name", self.task) != self.task:
            raise ValueError(f"The DAPG {self.task} expert cannot act in the Adroit {env.task_name} env.")

    def act(self, env) -> np.ndarray:
        return np.clip(self.network(env.state_vector()), -1.0, 1.0).astype(np.float32)
