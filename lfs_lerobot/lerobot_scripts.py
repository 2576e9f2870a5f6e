"""Print and run one of LeRobot's own console scripts."""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from lfs_lerobot.presets import PresetError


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
    process = subprocess.Popen([script_path(name), *args], env={**os.environ, **env} if env else None)
    try:
        return process.wait()
    except KeyboardInterrupt:
        # Ctrl-C reached the script too: let it shut down cleanly (lerobot-record finalizes the episodes
        # saved so far and stops the robot) instead of killing it, as subprocess.run would.
        return process.wait()
