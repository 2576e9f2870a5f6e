"""A warm process that starts LeRobot's console scripts by forking, so many runs import LeRobot once.

Importing `lerobot-train` takes 8-9 s on a 2-core CPU (torch, torchvision's dynamo, datasets,
transformers' tokenizers), and a test suite or a study starts it dozens of times. With the server on,
`run_script` (lerobot_scripts.py) sends the script's name, arguments, environment, working directory
and its own stdin/stdout/stderr to this process, which imports the script's module once, forks, and
runs the script's entry point in the child: a new process per run, as with `subprocess`, in the
caller's process group (Ctrl-C and `killpg` reach it), writing to the caller's streams, its exit code
(negative: the signal that ended it) sent back when it ends.

What is fixed at import stays the server's: the server is started with the caller's environment and
serves only requests whose environment is the same but for the per-run variables (`PER_RUN`); another
environment starts another server. The malloc tunables, which glibc reads at a process's start only,
are applied with `mallopt` in the child. Off unless asked for: `LFS_SCRIPT_SERVER=1`, or
`lerobot_scripts.use_script_server()` (the test suite's conftest).

Run as `python -m lfs_lerobot.script_server <socket>`: it serves until its stdin closes (its client
is gone). It imports nothing of lfs_lerobot, so that each run imports the plugin with its own settings.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import importlib
import json
import os
import select
import signal
import socket
import sys
import threading
import traceback
from importlib.metadata import entry_points

# Read by the plugin when the run imports it, or applied in the child (malloc): never at the server's import.
PER_RUN = ("LFS_FRAME_CACHE", "LFS_TRAIN_LOSS", "MALLOC_MMAP_MAX_", "MALLOC_TRIM_THRESHOLD_")
_MALLOPT = {"MALLOC_MMAP_MAX_": -4, "MALLOC_TRIM_THRESHOLD_": -1}  # glibc's M_MMAP_MAX, M_TRIM_THRESHOLD
MAX_MESSAGE = 1 << 20


def entry_point(name: str):
    """The function behind console script `name` (LeRobot's `lerobot-train` is lerobot_train:main)."""
    found = entry_points(group="console_scripts", name=name)
    if not found:
        raise LookupError(f"no console script {name!r} is installed")
    point = next(iter(found))
    module, _, attr = point.value.partition(":")
    function = importlib.import_module(module)
    for part in attr.split("."):
        function = getattr(function, part)
    return function


def _apply_malloc_tunables(env: dict[str, str]) -> None:
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return
    libc.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    for key, option in _MALLOPT.items():
        if key in env:  # mallopt takes a C int: a larger threshold (1 << 40) is "never", as 2**31 - 1 is
            libc.mallopt(option, min(int(env[key]), 2**31 - 1))


def _child(function, request: dict, fds: list[int], closing: list) -> None:
    """Runs in the forked child: become the script's process, run it, exit with its code."""
    code = 1
    try:
        for other in closing:  # the server's socket, the clients' connections, the other runs' pidfds
            other.close() if isinstance(other, socket.socket) else os.close(other)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        for target, fd in enumerate(fds):
            os.dup2(fd, target)
            os.close(fd)
        sys.stdout.reconfigure(line_buffering=os.isatty(1))  # as a process started on these streams
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update(request["env"])
        _apply_malloc_tunables(request["env"])
        if "numpy" in sys.modules:  # a fresh process draws numpy's global seed from the OS: so does this one
            sys.modules["numpy"].random.seed()
        sys.argv = [request["argv0"], *request["args"]]
        try:
            result = function()
            code = result if isinstance(result, int) else 0
        except SystemExit as stop:
            if stop.code is None or isinstance(stop.code, int):
                code = stop.code or 0
            else:
                print(stop.code, file=sys.stderr)
                code = 1
        except KeyboardInterrupt:
            _finish()
            signal.signal(signal.SIGINT, signal.SIG_DFL)  # ended by Ctrl-C, as Python's own exit says it
            os.kill(os.getpid(), signal.SIGINT)
        except BaseException:
            traceback.print_exc()
            code = 1
        _finish()
    finally:
        os._exit(code)


def _finish() -> None:
    """What the interpreter does at exit: join non-daemon threads, run atexit, flush."""
    shutdown = getattr(threading, "_shutdown", None)
    if shutdown is not None:
        shutdown()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()


def serve(path: str) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is for the runs (same process group), not for us
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    listener.bind(path)
    listener.listen(16)
    running: dict[int, tuple[int, socket.socket]] = {}  # pidfd -> (pid, the client's connection)
    print("ready", flush=True)
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)  # the client read "ready"; nothing else goes there
    while True:
        readable, _, _ = select.select([listener, sys.stdin, *running], [], [])
        for ready in readable:
            if ready is sys.stdin:
                if not os.read(sys.stdin.fileno(), 1):
                    return  # the client is gone; runs still going keep running, as subprocesses would
            elif ready is listener:
                _start(listener, running)
            else:
                pid, conn = running.pop(ready)
                _, status = os.waitpid(pid, 0)
                os.close(ready)
                with contextlib.suppress(OSError):
                    conn.send(json.dumps({"exit": os.waitstatus_to_exitcode(status)}).encode())
                conn.close()


def _start(listener: socket.socket, running: dict) -> None:
    conn, _ = listener.accept()
    try:
        message, fds, _, _ = socket.recv_fds(conn, MAX_MESSAGE, 3)
        request = json.loads(message)
        function = entry_point(request["name"])  # imported here, once: what every later fork inherits
    except Exception as error:  # noqa: BLE001  (any failure is the client's to report)
        conn.send(json.dumps({"error": f"{type(error).__name__}: {error}"}).encode())
        conn.close()
        return
    sys.stderr.flush()
    sys.stdout.flush()
    pid = os.fork()
    if pid == 0:
        _child(function, request, fds, [listener, conn, *running, *(c for _, c in running.values())])
    for fd in fds:
        os.close(fd)
    conn.send(json.dumps({"pid": pid}).encode())
    running[os.pidfd_open(pid)] = (pid, conn)


if __name__ == "__main__":
    serve(sys.argv[1])
