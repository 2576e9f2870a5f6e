"""LeRobot's own plugin discovery must find our types (its import errors are only logged)."""

import importlib.metadata
import json
import subprocess
import sys

DISCOVERY = """
import json, logging
from lerobot.utils.import_utils import register_third_party_plugins
errors = []
class Catch(logging.Handler):
    def emit(self, record):
        errors.append(record.getMessage())
logging.getLogger().addHandler(Catch(level=logging.ERROR))
register_third_party_plugins()
from lerobot.configs.policies import PreTrainedConfig
from lerobot.envs.configs import EnvConfig
print(json.dumps({"policies": sorted(PreTrainedConfig.get_known_choices()),
                  "envs": sorted(EnvConfig.get_known_choices()), "errors": errors}))
"""


def test_distribution_name_is_an_importable_lerobot_policy_module():
    name = importlib.metadata.distribution("lerobot_policy_lfs").metadata["Name"]
    assert name == "lerobot_policy_lfs"
    importlib.import_module(name)


def test_lerobot_discovery_registers_our_types_in_a_fresh_interpreter():
    out = subprocess.run([sys.executable, "-c", DISCOVERY], capture_output=True, text=True, check=True)
    found = json.loads(out.stdout.strip().splitlines()[-1])
    assert found["errors"] == []
    assert {"lfs", "lfs_aug"} <= set(found["policies"])
    assert "lfs_dmc" in found["envs"]
