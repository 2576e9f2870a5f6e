"""`lerobot record push=true`: the recorded dataset goes to the Hub with LeRobot's own
LeRobotDataset.push_to_hub once meta/lfs_lerobot.json is written (recorded here, not made: this offline
machine cannot reach the Hub; docs/hub.md)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from support import fails
from twin_recording import record_args

from lfs_lerobot import hub
from lfs_lerobot.cli import main

pytestmark = pytest.mark.slow


def test_record_pushes_the_finished_dataset_with_its_metadata(twin_dataset, tmp_path, monkeypatch, capsys):
    from lerobot.datasets import LeRobotDataset

    pushes = []

    def push_to_hub(self, *args, **kwargs):
        pushes.append({"repo_id": self.repo_id, "root": Path(self.root),
                       "ours": (Path(self.root) / "meta" / "lfs_lerobot.json").is_file()})

    monkeypatch.setattr(LeRobotDataset, "push_to_hub", push_to_hub)
    root = tmp_path / "xarm_pick"
    shutil.copytree(twin_dataset, root)
    (root / "meta" / "lfs_lerobot.json").unlink()  # written again by `lerobot record`, before the push
    args = [*record_args(root), "push=true", "repo_id=alice/xarm_pick"]
    assert "HF_HUB_OFFLINE" in fails(capsys, *args) and not pushes  # offline: refused before recording
    monkeypatch.setattr(hub, "offline", lambda: False)
    assert main(args) == 0  # the 2 episodes are there already: nothing to record, then the push
    assert pushes == [{"repo_id": "alice/xarm_pick", "root": root, "ours": True}]
    assert "huggingface.co/datasets/alice/xarm_pick" in capsys.readouterr().out
