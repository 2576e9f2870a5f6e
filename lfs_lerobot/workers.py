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
import os
from multiprocessing import forkserver
from multiprocessing.context import BaseContext

# Imported by the server before it forks: the calling script first (as `spawn` imports it in each
# worker, so what it defines at its top level holds in the workers), then what a worker unpickles.
PRELOAD = ("__main__", "lfs_lerobot.collect", "lfs_lerobot.envs.configuration_envs")
# Variables whose change starts no new server: PyOpenGL's platform, which dm_control's import sets from
# MUJOCO_GL (inherited anyway), and pytest's name of the running test, which changes with every test.
IGNORED = ("PYOPENGL_PLATFORM", "PYTEST_CURRENT_TEST")
_server_environment: dict[str, str] | None = None  # what the server started with, when this module saw it


def forkserver_context() -> BaseContext:
    """The forkserver context, its server (when this call starts it) importing `PRELOAD` first. A server
    already running keeps what it imported: its workers import the rest themselves.

    A worker inherits the server's environment, not the caller's: where this process's environment
    changed since it started the server ($HF_LEROBOT_HOME, MUJOCO_GL, ...), the server is stopped
    here and the next worker starts a new one with the environment as it is now."""
    global _server_environment
    server = forkserver._forkserver  # the one server of this process (CPython's multiprocessing)
    environment = {k: v for k, v in os.environ.items() if k not in IGNORED}
    if server._forkserver_pid is not None and _server_environment not in (None, environment):
        server._stop()  # workers already forked keep running
    if server._forkserver_pid is None:
        _server_environment = environment
    multiprocessing.set_forkserver_preload(list(PRELOAD))
    return multiprocessing.get_context("forkserver")
