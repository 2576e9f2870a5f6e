"""A `root=`, `output_dir=` or `.rrd` path where no folder can be made or nothing written: every subcommand
that takes one answers with one line naming the key (exit code 2, no traceback), before anything starts,
and leaves the disk as it was.

The tests run as root, which ignores permission bits, so unwritable means a path under a regular file
(no folder can be made there) or under /proc (the kernel refuses new folders to everyone)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from safetensors.torch import save_file
from support import fails, snapshot

from lfs_lerobot.cli.args import unwritable

# (subcommand, its required keys, the key given the bad path, what that key names: a folder or a file)
CASES = [
    ("collect", ["dataset=dmc_reacher_easy"], "root", "folder"),
    ("record", ["robot=xarm7_sim", "task=reach"], "root", "folder"),
    ("train", ["policy=lfs", "dataset=dmc_reacher_easy"], "output_dir", "folder"),
    ("train", ["policy=lfs", "dataset=dmc_reacher_easy"], "root", "folder"),  # read: no dataset can be there
    ("eval", ["policy=<checkpoint>"], "output_dir", "folder"),
    ("eval", ["policy=<checkpoint>", "robot=xarm7_sim", "task=reach"], "output_dir", "folder"),
    ("eval", ["policy=<checkpoint>", "dataset=dmc_reacher_easy"], "root", "folder"),
    ("eval", ["policy=<checkpoint>"], "viz", "file"),
    ("study", ["study=reacher_cpu"], "output_dir", "folder"),
    ("study", ["study=reacher_cpu"], "root", "folder"),
    ("report", ["studies=reacher_cpu"], "output_dir", "folder"),
    ("viz", ["dataset=dmc_reacher_easy"], "save", "file"),
    ("viz", ["dataset=dmc_reacher_easy"], "root", "folder"),
]


@pytest.fixture
def place(tmp_path) -> Path:
    (tmp_path / "file").write_text("a regular file")
    model = tmp_path / "checkpoint"
    model.mkdir()
    (model / "config.json").write_text('{"type": "lfs"}')
    save_file({"w": torch.zeros(4)}, model / "model.safetensors")
    return tmp_path


def bad_paths(place: Path, kind: str) -> list[str]:
    if kind == "file":  # an .rrd file's folder must exist (a missing one: test_bad_input.py)
        return [str(place / "file" / "out.rrd"), "/proc/out.rrd"]
    return [str(place / "file" / "sub"), str(place / "file" / "deeper" / "sub"), "/proc/lerobot-test/sub"]


def case_id(name: str, required: list[str], key: str) -> str:
    return "-".join([name, *(r.split("=")[0] for r in required[1:]), key])


@pytest.mark.parametrize(("name", "required", "key", "kind"), CASES,
                         ids=[case_id(n, r, k) for n, r, k, _ in CASES])
def test_an_unwritable_path_is_one_line_naming_the_key_and_nothing_changes(name, required, key, kind, place,
                                                                           capsys):
    required = [r.replace("<checkpoint>", str(place / "checkpoint")) for r in required]
    before = snapshot(place)
    for bad in bad_paths(place, kind):
        line = fails(capsys, name, *required, f"{key}={bad}")
        assert line.startswith(f"error: {key}={bad}: "), line
        where = "/proc" if bad.startswith("/proc") else str(place / "file")
        assert where in line and ("not a folder" in line or "nothing can be written" in line), line
        assert "pass root=" in line or ("expected a" in line and "write in" in line), line  # what to do
        assert capsys.readouterr() == ("", "")  # nothing started, nothing printed after
        assert snapshot(place) == before
        assert sorted(p.name for p in place.iterdir()) == ["checkpoint", "file"]  # no folder left behind


def test_the_check_makes_nothing_where_a_folder_can_be_made(tmp_path):
    assert unwritable(tmp_path / "new" / "deeper") is None and list(tmp_path.iterdir()) == []
    assert unwritable(tmp_path) is None and list(tmp_path.iterdir()) == []
    (tmp_path / "file").write_text("x")
    assert unwritable(tmp_path / "file" / "sub") == \
        f"{tmp_path / 'file'} is not a folder, so no folder can be made in it"
    assert unwritable(Path("/proc/lerobot-test")).startswith("nothing can be written in /proc (")
