"""An oracle from the `oracle:` section of a dataset preset: `kind` picks the class, the other keys
are its parameters."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from lfs_lerobot.oracles.dapg import DapgOracle
from lfs_lerobot.oracles.reacher import ReacherIkOracle
from lfs_lerobot.oracles.sac import SacOracle


class Oracle(Protocol):
    def describe(self) -> dict[str, Any]:
        """Kind, version, parameters and (for weight files) the file's sha256, for dataset metadata."""

    def reset(self, env) -> None: ...

    def act(self, env) -> np.ndarray:
        """The action for the env's current true state (`env` is the unwrapped simulator env)."""


ORACLE_KINDS: dict[str, type] = {"reacher_ik": ReacherIkOracle, "dapg": DapgOracle, "sac": SacOracle}


def make_oracle(spec: dict[str, Any]) -> Oracle:
    params = dict(spec)
    kind = params.pop("kind", None)
    if kind not in ORACLE_KINDS:
        raise ValueError(f"Unknown oracle kind '{kind}'. Valid kinds: {', '.join(ORACLE_KINDS)}.")
    return ORACLE_KINDS[kind](**params)
