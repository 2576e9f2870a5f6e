"""Worker processes for simulators (the collection's pool, the evaluation's parallel envs), forked from
one forkserver that imported torch, LeRobot and this package once.

A spawned worker imports those itself (seconds of CPU each): with two workers that is paid twice,
beside the calling process. The forkserver pays it once; its workers start from a copy of it. It does
not import the simulators (dm_control opens its EGL display at import), so each worker opens its own
display and builds its own simulator. LeRobot's AsyncVectorEnv asks for the forkserver context too,
so both share the one server (docs/performance.md, bench/worker_start.py).
"""

from __future__ import annotations

import multiprocessing
from multiprocessing.context import BaseContext

# Imported by the server before it forks: the calling script first (as `spawn` imports it in each
# worker, so what it defines at its top level holds in the workers), then what a worker unpickles.
PRELOAD = ("__main__", "lfs_lerobot.collect", "lfs_lerobot.envs.configuration_envs")


def forkserver_context() -> BaseContext:
    """The forkserver context, its server (when this call starts it) importing `PRELOAD` first. A server
    already running keeps what it imported: its workers import the rest themselves."""
    multiprocessing.set_forkserver_preload(list(PRELOAD))
    return multiprocessing.get_context("forkserver")
