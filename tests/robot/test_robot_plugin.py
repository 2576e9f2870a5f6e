"""LeRobot's own plugin discovery registers the xArm robots, teleops and env, without loading SDKs."""

import json
import subprocess
import sys

DISCOVERY = """
import json, logging, sys
from lerobot.utils.import_utils import register_third_party_plugins
errors = []
class Catch(logging.Handler):
    def emit(self, record):
        errors.append(record.getMessage())
logging.getLogger().addHandler(Catch(level=logging.ERROR))
register_third_party_plugins()
from lerobot.envs.configs import EnvConfig
from lerobot.robots.config import RobotConfig
from lerobot.teleoperators.config import TeleoperatorConfig
from lerobot.robots.utils import make_robot_from_config
robot = make_robot_from_config(RobotConfig.get_choice_class("xarm_sim")(task="pick"))
print(json.dumps({"robots": sorted(RobotConfig.get_known_choices()),
                  "teleops": sorted(TeleoperatorConfig.get_known_choices()),
                  "envs": sorted(EnvConfig.get_known_choices()), "errors": errors,
                  "robot_class": type(robot).__name__,
                  "heavy": [m for m in ("mujoco", "xarm", "pyspacemouse", "pyrealsense2")
                            if m in sys.modules]}))
"""


def test_discovery_registers_the_xarm_types_lazily():
    out = subprocess.run([sys.executable, "-c", DISCOVERY], capture_output=True, text=True, check=True)
    found = json.loads(out.stdout.strip().splitlines()[-1])
    assert found["errors"] == []
    assert {"xarm", "xarm_sim"} <= set(found["robots"])
    assert {"spacemouse", "scripted"} <= set(found["teleops"])
    assert "lfs_xarm_sim" in found["envs"]
    assert found["robot_class"] == "XarmSim"  # LeRobot's device lookup finds the lazily exported class
    assert found["heavy"] == []  # registration and construction load no simulator or hardware SDK
