"""Shared fixtures: tiny real datasets collected by the real oracle and simulator."""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

# pytest-xdist's workers share the machine's cores: each worker, and every process it starts, gets its
# share of them, so that two workers' torch thread pools do not take turns on the same cores. Set before
# torch is imported; an OMP_NUM_THREADS in the environment wins.
_WORKERS = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
if _WORKERS > 1:
    os.environ.setdefault("OMP_NUM_THREADS", str(max(1, (os.cpu_count() or 1) // _WORKERS)))
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")
# Whatever a test leaves in $HF_LEROBOT_HOME (caches, fingerprint memos) goes to a folder of its own,
# never into the user's datasets; set before LeRobot reads it at import.
_HOME = tempfile.mkdtemp(prefix="lfs-lerobot-tests-home-")
os.environ["HF_LEROBOT_HOME"] = _HOME
atexit.register(shutil.rmtree, _HOME, ignore_errors=True)

# The network guard (tests/netguard/): this process and every Python process a test starts refuse any
# connection off this machine and log it; `_no_network_beyond_loopback` fails the test that made it.
_NETGUARD = Path(__file__).parent / "netguard"
os.environ["PYTHONPATH"] = os.pathsep.join([str(_NETGUARD), *filter(None, [os.environ.get("PYTHONPATH")])])
_NETGUARD_LOG = os.path.join(_HOME, "netguard.log")
os.environ["LFS_NETGUARD_LOG"] = _NETGUARD_LOG
sys.path.insert(0, str(_NETGUARD))
import lfs_test_netguard  # noqa: E402

lfs_test_netguard.install()

from support import TINY_ENV, reacher_plan  # noqa: E402

# LeRobot's scripts started by the tests in this process are forked from a server that imported them
# once (lfs_lerobot/script_server.py): the suite starts them about a hundred times, 8-9 s of import
# each. Commands a test starts as processes of their own (the kill and Ctrl-C tests) use subprocesses,
# as `lerobot` does by default; tests/test_script_server.py checks that the two give the same results.
if os.environ.get("LFS_TEST_SCRIPT_SERVER", "1") == "1":
    from lfs_lerobot.lerobot_scripts import use_script_server  # noqa: E402

    use_script_server(also_per_run=("PYTEST_CURRENT_TEST",))

from lfs_lerobot.collect import collect  # noqa: E402


def pytest_collection_modifyitems(config, items):
    """Files with slow tests first, each file's tests in their order: pytest-xdist hands out whole files
    (`--dist loadfile`) in this order, so the many quick files come last and keep both workers busy to
    the end, instead of a long file starting last on one worker while the other idles."""
    slow = {item.path for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.path not in slow)  # stable: the order within each group is kept


@pytest.fixture(scope="session")
def tiny_reacher_dataset(tmp_path_factory) -> Path:
    """2 episodes x 12 frames of 32x32 reacher, collected once per test session."""
    return collect(reacher_plan(tmp_path_factory.mktemp("data") / "reacher"))


@pytest.fixture(scope="session")
def weight_files(tmp_path_factory) -> dict[str, Path]:
    """Random-weight checkpoints of R3M, PVR (conv5, l3, l4) and MVP in their published formats."""
    from weight_files import write_all

    return write_all(tmp_path_factory.mktemp("weights"))


@pytest.fixture(scope="session")
def tiny_walker_dataset(tmp_path_factory):
    """2 episodes x 12 frames of 32x32 walker_stand: a dense reward, so two different policies get
    different returns (reacher's is 0 or 1 per step, and 0 for a barely trained policy).
    Its SAC oracle is trained for 200 random-action steps only: the demos need not be good here."""
    from lfs_lerobot.collect import CollectionPlan, collect
    from lfs_lerobot.presets import load_preset

    home = tmp_path_factory.mktemp("home")
    preset = load_preset("dataset", "dmc_walker_stand")
    plan = CollectionPlan(preset="dmc_walker_stand",
                          env={**preset["env"], **TINY_ENV},
                          oracle={**preset["oracle"], "steps": 200, "episode_length": 12}, episodes=2,
                          root=home / "walker")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("HF_LEROBOT_HOME", str(home))  # the oracle's cache
        return collect(plan)


class NetworkAttempts:
    """What the guard refused during the current test; `take()` claims them (a test of the guard)."""

    def __init__(self):
        self.offset = os.path.getsize(_NETGUARD_LOG) if os.path.exists(_NETGUARD_LOG) else 0

    def take(self) -> list[str]:
        lines, self.offset = lfs_test_netguard.read_log(_NETGUARD_LOG, self.offset)
        return lines


@pytest.fixture(autouse=True)
def _no_network_beyond_loopback(request):
    """Fails any test whose process, or a subprocess of it, tried to reach an address off this machine."""
    attempts = NetworkAttempts()
    request.node.network_attempts = attempts
    yield attempts
    refused = attempts.take()
    if refused:
        pytest.fail("the test tried to reach the network beyond loopback:\n" + "\n".join(refused[:5]),
                    pytrace=False)


@pytest.fixture
def network_attempts(_no_network_beyond_loopback) -> NetworkAttempts:
    return _no_network_beyond_loopback
