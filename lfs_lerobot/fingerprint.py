"""Content fingerprints of LeRobot datasets: a sha256 over the sha256 of every meta, data and video file.

The same data collected twice gives the same fingerprint: a JSON file is hashed in its canonical form
(sorted keys; LeRobot writes `meta/stats.json`'s features in an order that changes from one process to
the next), and `meta/lfs_lerobot.json` without the times it records (dataset_meta.content_of).

Hashing gigabytes of video on every run would not pay, so each file's hash is computed once per file
version and memoized in `$HF_LEROBOT_HOME/lfs/fingerprints/<root hash>.json` (paths.py; or `memo_dir`),
keyed by its size, modification time and inode: any rewrite of a file, even one that keeps its size, makes it
hashed again. (A change made while forging the modification time back is not seen.) A memo that cannot
be written (a read-only home) only costs the hashing again.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from lfs_lerobot.dataset_meta import METADATA_FILE, content_of
from lfs_lerobot.hashing import sha256_file
from lfs_lerobot.paths import fingerprint_dir

FOLDERS = ("meta", "data", "videos")
SCHEME = 2  # in the memo's name: a memo of version 1 held raw hashes of the JSON files


def file_sha256(path: Path, rel: str) -> str:
    """A file's content hash: its bytes', or for JSON its canonical form's (see the module's doc)."""
    if path.suffix != ".json":
        return sha256_file(path)
    try:
        content = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return sha256_file(path)  # not JSON after all: its bytes, which still follow any change
    if rel == METADATA_FILE and isinstance(content, dict):
        content = content_of(content)
    return hashlib.sha256(json.dumps(content, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _read_memo(path: Path) -> dict[str, list]:
    try:
        memo = json.loads(path.read_text())
        return memo if isinstance(memo, dict) else {}
    except (OSError, ValueError):
        return {}


def dataset_fingerprint(root: Path, memo_dir: Path | None = None) -> str:
    """sha256 of (relative path, content sha256) of every file under meta/, data/ and videos/."""
    root = Path(root).resolve()
    name = hashlib.sha256(str(root).encode()).hexdigest()[:24]
    memo_file = (memo_dir or fingerprint_dir()) / f"{name}-v{SCHEME}.json"
    memo = _read_memo(memo_file)
    entries: dict[str, list] = {}
    digest = hashlib.sha256()
    for folder in FOLDERS:
        for path in sorted(p for p in (root / folder).rglob("*") if p.is_file()):
            rel = path.relative_to(root).as_posix()
            stat = path.stat()
            key = [stat.st_size, stat.st_mtime_ns, stat.st_ino]
            known = memo.get(rel)
            sha = known[3] if isinstance(known, list) and known[:3] == key else file_sha256(path, rel)
            entries[rel] = [*key, sha]
            digest.update(f"{rel}:{sha}\n".encode())
    if entries != memo:
        try:
            memo_file.parent.mkdir(parents=True, exist_ok=True)
            tmp = memo_file.with_name(f".{memo_file.name}.{os.getpid()}.tmp")
            tmp.write_text(json.dumps(entries))
            os.replace(tmp, memo_file)
        except OSError:
            pass
    return digest.hexdigest()
