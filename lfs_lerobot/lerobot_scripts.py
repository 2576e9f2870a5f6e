"""Print and run one of LeRobot's own console scripts: as a subprocess, or forked from a warm server
that imported it once (script_server.py; `LFS_SCRIPT_SERVER=1` or `use_script_server()`)."""

from __future__ import annotations

import atexit
import json
import os
import shlex
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

from lfs_lerobot.presets import PresetError
from lfs_lerobot.script_server import MAX_MESSAGE, PER_RUN

_server_wanted = False
_also_per_run: tuple[str, ...] = ()


def script_path(name: str) -> str:
    beside = Path(sys.executable).with_name(name)  # the venv's own scripts come first
    found = str(beside) if beside.exists() else shutil.which(name)
    if not found:
        raise PresetError(f"LeRobot's `{name}` command was not found; install lerobot in this environment.")
    return found


def run_script(name: str, args: list[str], env: dict[str, str] | None = None) -> int:
    """Run LeRobot's `name` script; `env`: extra environment variables, shown with the command."""
    shown = " ".join(f"{k}={shlex.quote(v)}" for k, v in (env or {}).items())
    print(f"Equivalent LeRobot command:\n  {(shown + ' ') if shown else ''}{shlex.join([name, *args])}\n",
          flush=True)
    path, full_env = script_path(name), {**os.environ, **(env or {})}
    if _server_wanted or os.environ.get("LFS_SCRIPT_SERVER") == "1":
        server = _server_for(full_env)
        if server is not None:
            return server.run(name, path, args, full_env)
    process = subprocess.Popen([path, *args], env=full_env)
    try:
        return process.wait()
    except KeyboardInterrupt:
        # Ctrl-C reached the script too: let it shut down cleanly (lerobot-record finalizes the episodes
        # saved so far and stops the robot) instead of killing it, as subprocess.run would.
        return process.wait()


def use_script_server(on: bool = True, also_per_run: tuple[str, ...] = ()) -> None:
    """Run this process's scripts through the script server from now on (the test suite does);
    `also_per_run`: more variables that no import reads, so a change of them needs no other server
    (pytest's PYTEST_CURRENT_TEST, which changes with every test)."""
    global _server_wanted, _also_per_run
    _server_wanted = on
    _also_per_run = tuple(also_per_run)


class ScriptServer:
    """A running script_server.py, started with `env`, and how to run a script through it."""

    def __init__(self, env: dict[str, str]):
        self.key = server_key(env)
        self.owner = os.getpid()
        self.folder = tempfile.mkdtemp(prefix="lfs-script-server-")
        self.socket = os.path.join(self.folder, "socket")
        self.process = subprocess.Popen([sys.executable, "-m", "lfs_lerobot.script_server", self.socket],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        if self.process.stdout.readline().strip() != b"ready":
            self.close()
            raise OSError("the script server did not start")

    def run(self, name: str, path: str, args: list[str], env: dict[str, str]) -> int:
        """Run console script `name` with `args`, this process's streams and working directory."""
        request = {"name": name, "argv0": path, "args": args, "env": env, "cwd": os.getcwd()}
        with socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET) as conn:
            conn.connect(self.socket)
            socket.send_fds(conn, [json.dumps(request).encode()], [0, 1, 2])
            started = json.loads(conn.recv(MAX_MESSAGE) or b"{}")
            if "pid" not in started:
                raise PresetError(f"LeRobot's `{name}` could not start: {started.get('error', 'no reply')}")
            while True:
                try:
                    ended = conn.recv(MAX_MESSAGE)
                    break
                except KeyboardInterrupt:
                    continue  # Ctrl-C reached the script too (same process group): wait for it to end
        if not ended:  # the server went away mid-run
            raise PresetError(f"LeRobot's `{name}` (pid {started['pid']}) was lost with the script server.")
        return json.loads(ended)["exit"]

    def close(self) -> None:
        if self.process.poll() is None and self.process.stdin:
            self.process.stdin.close()  # the server returns when its stdin closes
            self.process.wait()
        shutil.rmtree(self.folder, ignore_errors=True)


def server_key(env: dict[str, str]) -> dict[str, str]:
    """What a server's imports may have read: the environment but for the per-run variables."""
    return {k: v for k, v in env.items() if k not in PER_RUN and k not in _also_per_run}


# The servers this process started, the most recently used last. Three are kept (about 0.85 GB each):
# the usual environment's and two others', so that a test (or script) that switches to other
# environments and back does not start the usual one again; a fourth ends the least recently used.
KEPT_SERVERS = 3
_servers: list[ScriptServer] = []


def _server_for(env: dict[str, str]) -> ScriptServer | None:
    """This process's server for `env`: a running one started with the same environment, else a new
    one; None (a plain subprocess then) where a server cannot start."""
    global _servers
    key = server_key(env)
    mine = [s for s in _servers if s.owner == os.getpid()]  # a forked child forgets its parent's servers
    server = next((s for s in mine if s.key == key and s.process.poll() is None), None)
    if server is None:
        try:
            server = ScriptServer(env)
        except OSError as error:
            print(f"warning: {error}; running the script as a subprocess", file=sys.stderr)
            return None
        atexit.register(server.close)
    mine = [s for s in mine if s is not server] + [server]
    for old in mine[:-KEPT_SERVERS]:
        old.close()
    _servers = mine[-KEPT_SERVERS:]
    return server
