import json

import pytest

from lfs_lerobot.presets import PresetError, preset_names
from lfs_lerobot.robot.configuration_xarm import XarmConfig, XarmSimConfig
from lfs_lerobot.robot.robot_preset import make_robot_config, robot_fields, robot_flags


@pytest.mark.parametrize(("name", "cls"), [("xarm7", XarmConfig), ("xarm7_sim", XarmSimConfig)])
@pytest.mark.parametrize("task", ["reach", "pick"])
def test_robot_presets_decode_to_their_configs(name, cls, task):
    config = make_robot_config(robot_fields(name, task))
    assert type(config) is cls and config.task == task and config.fps == 10 and config.image_size == 256
    if name == "xarm7":
        assert config.ip and config.cameras["front"].type == "intelrealsense"
        flag = next(f for f in robot_flags(robot_fields(name, task)) if f.startswith("--robot.cameras="))
        assert json.loads(flag.split("=", 1)[1])["front"]["type"] == "intelrealsense"


def test_robot_and_dataset_presets_exist():
    assert preset_names("robot") == ["xarm7", "xarm7_sim"]
    assert {"xarm_reach", "xarm_pick"} <= set(preset_names("dataset"))


def test_bad_robot_settings_are_explained():
    with pytest.raises(PresetError, match="valid tasks are reach, pick"):
        robot_fields("xarm7_sim", "push")
    with pytest.raises(PresetError, match="inside the workspace box"):
        make_robot_config(robot_fields("xarm7_sim", "reach", {"home": [2.0, 0.0, 0.2]}))
    with pytest.raises(PresetError, match="one camera named 'front'"):
        make_robot_config(robot_fields("xarm7", "reach", {"cameras": {"wrist": {
            "type": "opencv", "index_or_path": 0, "width": 640, "height": 480, "fps": 30}}}))
