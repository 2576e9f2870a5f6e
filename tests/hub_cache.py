"""A folder laid into a Hugging Face cache exactly where huggingface_hub's snapshot_download puts a
download: `<cache>/<type>s--<owner>--<name>/` with `blobs/<etag>` (the file contents),
`snapshots/<commit>/<path>` (relative symlinks to the blobs) and `refs/<revision>` (the commit)."""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path


def put_in_hub_cache(folder: Path, cache: Path, repo_id: str, repo_type: str = "model",
                     revisions: tuple[str, ...] = ("main",)) -> Path:
    """Every file of `folder` as the snapshot of `repo_id` at `revisions`; returns the snapshot folder."""
    owner, name = repo_id.split("/")
    storage = cache / f"{repo_type}s--{owner}--{name}"
    files = sorted(p for p in folder.rglob("*") if p.is_file())
    listing = hashlib.sha1()
    for path in files:
        listing.update(f"{path.relative_to(folder).as_posix()}:{_sha256(path)}\n".encode())
    commit = listing.hexdigest()  # 40 hex digits, as a git commit id
    snapshot = storage / "snapshots" / commit
    for path in files:
        blob = storage / "blobs" / _sha256(path)  # the etag of an LFS file is its sha256
        blob.parent.mkdir(parents=True, exist_ok=True)
        if not blob.exists():
            shutil.copyfile(path, blob)
        link = snapshot / path.relative_to(folder)
        link.parent.mkdir(parents=True, exist_ok=True)
        link.symlink_to(os.path.relpath(blob, link.parent))
    for revision in revisions:
        ref = storage / "refs" / revision
        ref.parent.mkdir(parents=True, exist_ok=True)
        ref.write_text(commit)  # huggingface_hub writes the commit without a newline
    return snapshot


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()
