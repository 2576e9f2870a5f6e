from types import SimpleNamespace

import pytest

from lfs_lerobot.robot.teleop.configuration_teleop import SpaceMouseConfig
from lfs_lerobot.robot.teleop.spacemouse import SpaceMouse, spacemouse_action


def test_puck_axes_and_buttons_map_to_the_keyboard_ee_keys():
    cfg = SpaceMouseConfig(deadzone=0.1, gain=2.0, signs=(1.0, -1.0, 1.0))
    action = spacemouse_action(SimpleNamespace(x=0.3, y=0.8, z=0.05, buttons=[1, 0]), cfg)
    assert action == {"delta_x": 0.6, "delta_y": -1.0, "delta_z": 0.0, "gripper": 0.0}
    assert spacemouse_action(SimpleNamespace(x=0, y=0, z=0, buttons=[0, 1]), cfg)["gripper"] == 2.0
    assert spacemouse_action(SimpleNamespace(x=0, y=0, z=0, buttons=[0, 0]), cfg)["gripper"] == 1.0


def test_missing_pyspacemouse_says_what_to_install(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_pyspacemouse(name, *args, **kwargs):
        if name == "pyspacemouse":
            raise ImportError("No module named 'pyspacemouse'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pyspacemouse)
    with pytest.raises(ImportError, match="pip install"):
        SpaceMouse(SpaceMouseConfig()).connect()
