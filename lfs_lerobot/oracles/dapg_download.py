"""The hand_dapg expert files: pinned by commit and sha256, downloaded once into the oracle cache.

`$HF_LEROBOT_HOME/lfs/oracles/dapg/<task>-v0.pickle` only ever holds a verified, complete file; a
preset may name a local copy instead (`path:`, or `lerobot collect ... oracle_path=<file>`), which is
verified the same way. Offline (HF_HUB_OFFLINE set) no download is tried.
"""

from __future__ import annotations

import os
from pathlib import Path
from urllib.request import urlopen

from lfs_lerobot.hashing import sha256_file
from lfs_lerobot.paths import oracle_dir
from lfs_lerobot.presets import UserError

HAND_DAPG_COMMIT = "9a1de23df6574e1b94e1da742e3326eb1f61c013"
URL = "https://raw.githubusercontent.com/aravindr93/hand_dapg/{commit}/dapg/policies/{task}-v0.pickle"
SHA256 = {
    "pen": "061dba4907a76b83139ae5a8d0809faa9774dd028d12ce869036b620bd728740",
    "relocate": "41432c3125c97a8eb101d5d482f062b1f9bb72239a3abccae7428ef0e66413fc",
}


def cache_path(task: str) -> Path:
    return oracle_dir("dapg") / f"{task}-v0.pickle"


def policy_url(task: str) -> str:
    return URL.format(commit=HAND_DAPG_COMMIT, task=task)


class DapgFileUnavailableError(UserError, RuntimeError):
    """The expert file is neither cached nor downloadable (offline, unreachable, or no such path)."""


class DapgFileRejectedError(UserError, ValueError):
    """A file that is not the published expert (its sha256 differs)."""


def _unavailable(task: str, target: Path, why: str) -> DapgFileUnavailableError:
    return DapgFileUnavailableError(
        f"The DAPG {task} expert is not cached at {target} and {why}. Get {policy_url(task)} "
        f"(sha256 {SHA256[task]}) onto this machine and pass it: `lerobot collect dataset=adroit_{task} "
        f"oracle_path=<file>`, or copy it to {target}."
    )


def _offline() -> bool:
    return os.environ.get("HF_HUB_OFFLINE", "").lower() in ("1", "true", "yes", "on")


def _download(task: str, target: Path) -> None:
    url = policy_url(task)
    if _offline():  # nothing is tried: an offline machine must not reach for the network
        raise _unavailable(task, target, "this machine is offline (HF_HUB_OFFLINE is set)")
    try:
        with urlopen(url, timeout=60) as response:
            data = response.read()
    except OSError as error:  # URLError, timeouts and HTTP errors are all OSErrors
        raise _unavailable(task, target, f"downloading it failed ({error})") from None
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(".tmp")
    tmp.write_bytes(data)
    digest = sha256_file(tmp)
    if digest != SHA256[task]:
        tmp.unlink()
        raise ValueError(f"The file downloaded from {url} has sha256 {digest}, expected {SHA256[task]}; "
                         "it was not saved.")
    os.replace(tmp, target)  # the cache only ever holds a verified, complete file


def resolve_policy_file(task: str, path: str | os.PathLike | None = None) -> tuple[Path, str]:
    """The verified local policy file for `task` (downloaded to the cache when needed), and its sha256."""
    if task not in SHA256:
        raise ValueError(f"Unknown DAPG task '{task}'. Valid tasks: {', '.join(SHA256)}.")
    if path is not None:
        file = Path(path).expanduser()
        if not file.is_file():
            raise DapgFileUnavailableError(f"DAPG policy file {file} does not exist (expected "
                                           f"{task}-v0.pickle from {policy_url(task)}).")
    else:
        file = cache_path(task)
        if not file.is_file():
            _download(task, file)
    digest = sha256_file(file)
    if digest != SHA256[task]:
        raise DapgFileRejectedError(f"{file} has sha256 {digest}, but the hand_dapg {task} expert has "
                                    f"{SHA256[task]}: refusing to load it. Use the file from "
                                    f"{policy_url(task)}.")
    return file, digest
