"""LeRobot's own plugin discovery must find our types (its import errors are only logged)."""

import importlib.metadata
import json
import subprocess
import sys

import pytest

DISCOVERY = """
import json, logging, sys
from lerobot.utils.import_utils import register_third_party_plugins
errors = []
class Catch(logging.Handler):
    def emit(self, record):
        errors.append(record.getMessage())
logging.getLogger().addHandler(Catch(level=logging.ERROR))
register_third_party_plugins()
from lerobot.configs.policies import PreTrainedConfig
from lerobot.envs.configs import EnvConfig
from lerobot.robots.config import RobotConfig
from lerobot.robots.utils import make_robot_from_config
from lerobot.teleoperators.config import TeleoperatorConfig
robot = make_robot_from_config(RobotConfig.get_choice_class("xarm_sim")(task="pick"))
print(json.dumps({"policies": sorted(PreTrainedConfig.get_known_choices()),
                  "envs": sorted(EnvConfig.get_known_choices()),
                  "robots": sorted(RobotConfig.get_known_choices()),
                  "teleops": sorted(TeleoperatorConfig.get_known_choices()), "errors": errors,
                  "robot_class": type(robot).__name__,
                  "heavy": [m for m in ("mujoco", "xarm", "pyspacemouse", "pyrealsense2")
                            if m in sys.modules]}))
"""


def test_distribution_name_is_an_importable_lerobot_policy_module():
    name = importlib.metadata.distribution("lerobot_policy_lfs").metadata["Name"]
    assert name == "lerobot_policy_lfs"
    importlib.import_module(name)


@pytest.fixture(scope="module")
def found() -> dict:
    """What LeRobot's own discovery registers, in a fresh interpreter."""
    out = subprocess.run([sys.executable, "-c", DISCOVERY], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_lerobot_discovery_registers_our_types_in_a_fresh_interpreter(found):
    assert found["errors"] == []
    assert {"lfs", "lfs_aug"} <= set(found["policies"])
    assert "lfs_dmc" in found["envs"]


def test_discovery_registers_the_xarm_types_lazily(found):
    assert found["errors"] == []
    assert {"xarm", "xarm_sim"} <= set(found["robots"])
    assert {"spacemouse", "scripted"} <= set(found["teleops"])
    assert "lfs_xarm_sim" in found["envs"]
    assert found["robot_class"] == "XarmSim"  # LeRobot's device lookup finds the lazily exported class
    assert found["heavy"] == []  # registration and construction load no simulator or hardware SDK
