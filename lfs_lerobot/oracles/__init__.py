"""Privileged oracles: experts that read the simulator's true state to produce demonstrations.

An oracle is built from the `oracle:` section of a dataset preset: `kind` picks the class,
the remaining keys are its parameters.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class Oracle(Protocol):
    def describe(self) -> dict[str, Any]:
        """Kind, version, parameters and (for weight files) the file's sha256, for dataset metadata."""

    def reset(self, env) -> None: ...

    def act(self, env) -> np.ndarray:
        """The action for the env's current true state (`env` is the unwrapped simulator env)."""


def make_oracle(spec: dict[str, Any]) -> Oracle:
    from lfs_lerobot.oracles.dapg import DapgOracle
    from lfs_lerobot.oracles.reacher import ReacherIkOracle
    from lfs_lerobot.oracles.sac import SacOracle

    kinds = {"reacher_ik": ReacherIkOracle, "dapg": DapgOracle, "sac": SacOracle}
    params = dict(spec)
    kind = params.pop("kind", None)
    if kind not in kinds:
        raise ValueError(f"Unknown oracle kind '{kind}'. Valid kinds: {', '.join(kinds)}.")
    return kinds[kind](**params)
