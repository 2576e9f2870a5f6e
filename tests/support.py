"""Helpers shared by the tests (plain functions; fixtures live in conftest.py)."""

from __future__ import annotations

import hashlib
import os
import signal
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from lfs_lerobot.collect import CollectionPlan
from lfs_lerobot.presets import load_preset

# Fast rendering (no shadows, reflections or multisampling: the software renderer's fixed cost per frame)
# wherever a test is not about the frames' look; tests/envs/ check both qualities against the simulators.
TINY_ENV = {"image_size": 32, "episode_length": 12, "render_quality": "fast"}
REPO_ROOT = Path(__file__).resolve().parents[1]
DAPG_DIR_ENV = "LFS_DAPG_DIR"  # a folder holding hand_dapg's pen-v0.pickle and relocate-v0.pickle


def dapg_file(task: str) -> Path:
    """The published DAPG expert for `task`: in $LFS_DAPG_DIR, else in ../shared/oracles/dapg beside the
    repository. Missing, the test is skipped, except under CI=true, where it fails (Adroit collection
    and the DAPG loader must not go untested there)."""
    folders = [Path(os.environ[DAPG_DIR_ENV]).expanduser()] if os.environ.get(DAPG_DIR_ENV) else []
    folders.append(REPO_ROOT.parent / "shared" / "oracles" / "dapg")
    for folder in folders:
        if (folder / f"{task}-v0.pickle").is_file():
            return folder / f"{task}-v0.pickle"
    skip_or_fail_under_ci(f"The DAPG {task} expert ({task}-v0.pickle) is in none of "
                          f"{', '.join(map(str, folders))}: set {DAPG_DIR_ENV}=<folder with the hand_dapg "
                          "policy files>.")


def skip_or_fail_under_ci(message: str) -> None:
    """Skip the test for a missing prerequisite, except under CI=true, where it fails: what CI provides
    must never go untested there."""
    if os.environ.get("CI", "").lower() in ("true", "1"):
        pytest.fail(message)
    pytest.skip(message)


def reacher_plan(root: Path | None, episodes: int = 2, workers: int | None = 1, **env) -> CollectionPlan:
    preset = load_preset("dataset", "dmc_reacher_easy")
    return CollectionPlan(preset="dmc_reacher_easy", env={**preset["env"], **TINY_ENV, **env},
                          oracle=preset["oracle"], episodes=episodes, root=root, workers=workers)


def read_rrd(path: Path, timeline: str | None = None) -> dict[str, list[dict]]:
    """Entity path -> its rows (column name -> value), read back with Rerun's own reader."""
    from rerun.experimental import RrdReader

    rows: dict[str, list[dict]] = defaultdict(list)
    for chunk in RrdReader(path).store().stream():
        rows[chunk.entity_path].extend(chunk.to_record_batch().to_pylist())
    if timeline is not None:  # chunks of one entity may come in any order
        for entity_rows in rows.values():
            entity_rows.sort(key=lambda r: r.get(timeline) or 0)
    return dict(rows)


def image(row: dict) -> np.ndarray:
    fmt = row["Image:format"][0]
    return np.asarray(row["Image:buffer"][0], np.uint8).reshape(fmt["height"], fmt["width"], -1)


def scalar(row: dict) -> float:
    return row["Scalars:scalars"][0]


# ----------------------------------------------------------------------------- provenance, written out


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def expected_fingerprint(root: Path) -> str:
    """A dataset's content fingerprint: sha256 of 'relative path:sha256' lines of meta/, data/, videos/,
    where a JSON file's sha256 is that of its sorted-keys compact dump, and meta/lfs_lerobot.json's
    leaves out the collection's times (`seconds_per_episode`, each episode's `seconds`)."""
    import hashlib
    import json

    def sha(path: Path) -> str:
        if path.suffix != ".json":
            return _sha256(path)
        content = json.loads(path.read_text())
        if path.name == "lfs_lerobot.json":
            content.pop("seconds_per_episode", None)
            for episode in content.get("episodes", []):
                episode.pop("seconds", None)
        return hashlib.sha256(json.dumps(content, sort_keys=True, separators=(",", ":")).encode()).hexdigest()

    lines = "".join(f"{p.relative_to(root).as_posix()}:{sha(p)}\n"
                    for folder in ("meta", "data", "videos")
                    for p in sorted(q for q in (Path(root) / folder).rglob("*") if q.is_file()))
    return hashlib.sha256(lines.encode()).hexdigest()


def expected_checkpoint_sha256(model_dir: Path) -> str:
    import hashlib

    lines = "".join(f"{p.relative_to(model_dir).as_posix()}:{_sha256(p)}\n"
                    for p in sorted(q for q in Path(model_dir).rglob("*") if q.is_file()))
    return hashlib.sha256(lines.encode()).hexdigest()


def assert_versions(versions: dict) -> None:
    """The recorded versions are those of the modules this process imports."""
    from importlib.metadata import version

    import dm_control
    import gymnasium_robotics
    import lerobot
    import mujoco
    import torch

    assert versions["torch"] == torch.__version__.split("+")[0]  # without the local build tag
    assert versions["mujoco"] == mujoco.__version__
    assert versions["lerobot"] == lerobot.__version__
    assert versions["dm_control"] == version("dm-control") and Path(dm_control.__file__).is_file()
    assert versions["gymnasium_robotics"] == gymnasium_robotics.__version__
    assert versions["lfs_lerobot"] == version("lerobot_policy_lfs")


def snapshot(folder: Path) -> dict[str, str]:
    """Every file under `folder` -> its sha256 (what a failed command must leave as it was)."""
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def fails(capsys, *argv: str) -> str:
    """The one line a user sees for `lerobot <argv>`, which must exit 2 without a traceback."""
    from lfs_lerobot.cli import main  # deferred: conftest imports this module before the CLI is needed

    code = main(list(argv))
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code == 2, (out[-2000:], err[-2000:])
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


def study_presets_in(folder: Path, monkeypatch) -> Path:
    """Study presets read from `folder` (made here) for the rest of the test; the other kinds as shipped."""
    from lfs_lerobot import presets

    folder.mkdir(parents=True, exist_ok=True)
    shipped = presets.preset_dir
    monkeypatch.setattr(presets, "preset_dir", lambda kind: folder if kind == "study" else shipped(kind))
    return folder


def ctrl_c_enabled() -> None:
    """`preexec_fn` of a child that a test stops with SIGINT: there SIGINT is delivered and handled by
    default, whatever the test runner inherited (one started in the background by a non-interactive
    shell has SIGINT ignored, and its children inherit that: Python then raises no KeyboardInterrupt)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)
