"""The DAPG oracle acts with the clipped mean of the decoded network."""

import numpy as np
import pytest
import support
from support import dapg_file

from lfs_lerobot.envs.adroit import AdroitEnv
from lfs_lerobot.oracles.dapg_download import SHA256
from lfs_lerobot.oracles.dapg_unpickler import DapgNetwork
from lfs_lerobot.oracles.factory import make_oracle


def numpy_forward(net: DapgNetwork, obs: np.ndarray) -> np.ndarray:
    """The documented mjrl FCNetwork, written out independently of DapgNetwork.__call__."""
    h = (obs.astype(np.float32) - net.in_shift) / (net.in_scale + 1e-8)
    h = np.tanh(net.weights[0] @ h + net.biases[0])
    h = np.tanh(net.weights[1] @ h + net.biases[1])
    return (net.weights[2] @ h + net.biases[2]) * net.out_scale + net.out_shift


@pytest.mark.parametrize("task", ["pen", "relocate"])
def test_the_oracle_acts_with_the_clipped_mean_of_the_network(task):
    oracle = make_oracle({"kind": "dapg", "task": task, "path": str(dapg_file(task))})
    env = AdroitEnv(task, cameras=[])
    env.reset(seed=0)
    oracle.reset(env)
    for _ in range(5):
        state = env.state_vector()
        action = oracle.act(env)
        assert action.dtype == np.float32 and np.abs(action).max() <= 1.0
        np.testing.assert_allclose(action, np.clip(numpy_forward(oracle.network, state), -1, 1), atol=1e-5)
        env.step(action)
    info = oracle.describe()
    assert info["kind"] == "dapg" and info["task"] == task and info["sha256"] == SHA256[task]


def test_the_relocate_expert_succeeds_which_checks_the_decoded_weights():
    env = AdroitEnv("relocate", cameras=[])
    oracle = make_oracle({"kind": "dapg", "task": "relocate", "path": str(dapg_file("relocate"))})
    env.reset(seed=0)
    oracle.reset(env)
    for _ in range(200):
        info = env.step(oracle.act(env))[-1]
    assert info["is_success"]


def test_an_expert_refuses_the_other_task():
    oracle = make_oracle({"kind": "dapg", "task": "pen", "path": str(dapg_file("pen"))})
    with pytest.raises(ValueError, match="relocate"):
        oracle.reset(AdroitEnv("relocate", cameras=[]))


def test_the_expert_files_are_found_by_env_var_and_their_absence_fails_under_ci(tmp_path, monkeypatch):
    monkeypatch.setattr(support, "REPO_ROOT", tmp_path / "clone")  # no ../shared beside this clone
    monkeypatch.setenv(support.DAPG_DIR_ENV, str(tmp_path / "mine"))
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match=r"pen-v0.pickle\) is in none of .*mine.*LFS_DAPG_DIR="):
        dapg_file("pen")
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception):
        dapg_file("pen")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "pen-v0.pickle").write_bytes(b"x")
    assert dapg_file("pen") == tmp_path / "mine" / "pen-v0.pickle"
