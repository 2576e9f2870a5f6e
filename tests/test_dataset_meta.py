"""Datasets collected before the redesign still load: `meta/lfs_lerobot.json` exactly as `lerobot collect
dataset=dmc_reacher_easy episodes=2 image_size=64 episode_length=20` wrote it then."""

from __future__ import annotations

import json

import pytest

from lfs_lerobot.cli import main
from lfs_lerobot.cli.train import lerobot_train_args
from lfs_lerobot.dataset_meta import METADATA_FILE, read_metadata

METADATA_JSON = (
    '{"preset": "dmc_reacher_easy", "env": {"action_repeat": 2, "cameras": ["fixed"], '
    '"episode_length": 20, "image_size": 64, "task": "reacher_easy", "type": "lfs_dmc"}, '
    '"oracle": {"kind": "reacher_ik", "version": "1", "kp": 3.0, "kd": 0.3, "sha256": null}, '
    '"seed": 0, "keep_only_successful": false, "action_noise": 1.0, '
    '"settings": {"preset": "dmc_reacher_easy", "env": {"action_repeat": 2, "cameras": ["fixed"], '
    '"episode_length": 20, "image_size": 64, "task": "reacher_easy", "type": "lfs_dmc"}, '
    '"oracle": {"kd": 0.3, "kind": "reacher_ik", "kp": 3.0}, "episodes": 2, "seed": 0, '
    '"keep_only_successful": false, "action_noise": 1.0}, "episodes": [{"slot": 0, "seed": 0, '
    '"return": 0.0, "success": false, "length": 20, "seconds": 10.411573680000004}, {"slot": 1, '
    '"seed": 1, "return": 27.0, "success": false, "length": 20, "seconds": 2.2066973359999906}], '
    '"mean_return": 13.5, "success_rate": 0.0, "seconds_per_episode": 6.309135507999997}'
)


@pytest.fixture
def old_dataset(tmp_path):
    root = tmp_path / "reacher"
    (root / "meta").mkdir(parents=True)
    (root / METADATA_FILE).write_text(METADATA_JSON)
    return root


def test_the_old_file_reads_back_as_written(old_dataset):
    assert read_metadata(old_dataset) == json.loads(METADATA_JSON)
    assert read_metadata(old_dataset.parent / "nothing") is None


def test_the_same_collect_command_finds_it_complete(old_dataset, capsys):
    """The collection settings it recorded are those today's presets give: nothing is collected again."""
    code = main(["collect", "dataset=dmc_reacher_easy", "episodes=2", "image_size=64", "episode_length=20",
                 f"root={old_dataset}"])
    assert code == 0 and "already complete" in capsys.readouterr().out


def test_training_rebuilds_its_env_and_schedule_from_it(old_dataset, tmp_path):
    args = lerobot_train_args({"policy": "lfs_aug", "dataset": "dmc_reacher_easy", "root": str(old_dataset),
                               "batch_size": "4", "protocol": "final", "output_dir": str(tmp_path / "run")})
    assert {"--env.image_size=64", "--env.episode_length=20", "--env.type=lfs_dmc"} <= set(args)
    assert "--steps=1000" in args  # 100 epochs x 40 frames / batch 4
