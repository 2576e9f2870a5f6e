import io
import os
import pickle
import pickletools
import urllib.error
from pathlib import Path

import numpy as np
import pytest

from lfs_lerobot.envs.adroit import AdroitEnv
from lfs_lerobot.oracles import dapg, make_oracle

ORACLES = Path("/work/shared/oracles/dapg")
needs_files = pytest.mark.skipif(not ORACLES.is_dir(), reason="shared DAPG policy files not present")


def shared(task: str) -> Path:
    return ORACLES / f"{task}-v0.pickle"


class Evil:
    def __reduce__(self):
        return os.system, ("echo pwned",)


@needs_files
@pytest.mark.parametrize(("task", "sizes"), [("pen", [45, 64, 64, 24]), ("relocate", [39, 32, 32, 30])])
def test_restricted_unpickler_loads_the_published_policies(task, sizes):
    net = dapg.load_policy_file(shared(task))
    assert [net.weights[0].shape[1]] + [w.shape[0] for w in net.weights] == sizes
    assert net.nonlinearity == "tanh"
    assert all(w.dtype == np.float32 and np.isfinite(w).all() for w in net.weights)
    assert net.in_shift.shape == net.in_scale.shape == (sizes[0],)
    assert net.out_shift.shape == net.out_scale.shape == (sizes[-1],)


@needs_files
def test_the_file_names_only_allow_listed_globals():
    """What pickletools sees in the file is exactly what the allow-list covers."""
    named = set()
    for op, arg, _ in pickletools.genops(shared("pen").read_bytes()):
        if op.name == "GLOBAL":
            named.add(tuple(arg.split(" ")))
    assert named <= set(dapg._ALLOWED)
    assert ("torch.storage", "_load_from_bytes") in named  # legacy storages, decoded by hand


@pytest.mark.parametrize("payload", [pickle.dumps(Evil(), protocol=2), pickle.dumps(Evil(), protocol=4),
                                     b"cos\nsystem\n(S'echo pwned'\ntR."])
def test_a_pickle_naming_anything_else_is_refused(tmp_path, payload):
    path = tmp_path / "evil.pickle"
    path.write_bytes(payload)
    with pytest.raises(pickle.UnpicklingError, match=r"Refusing to load '(os|posix)\.system'"):
        dapg.load_policy_file(path)


def test_a_storage_naming_anything_else_is_refused():
    with pytest.raises(pickle.UnpicklingError, match="Refusing"):
        dapg._StorageUnpickler(io.BytesIO(pickle.dumps(Evil(), protocol=2))).load()


def test_a_file_with_another_sha256_is_refused(tmp_path):
    path = tmp_path / "pen-v0.pickle"
    path.write_bytes(b"not the expert")
    with pytest.raises(ValueError, match="sha256 .* refusing to load"):
        make_oracle({"kind": "dapg", "task": "pen", "path": str(path)})


def test_a_missing_cache_file_is_downloaded_and_its_failure_names_the_url(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))

    def offline(url, timeout):
        raise urllib.error.URLError("network is unreachable")

    monkeypatch.setattr(dapg, "urlopen", offline)
    with pytest.raises(RuntimeError) as error:
        make_oracle({"kind": "dapg", "task": "pen"})
    message = str(error.value)
    assert dapg.policy_url("pen") in message and dapg.HAND_DAPG_COMMIT in message
    assert "path" in message and str(tmp_path / "lfs/oracles/dapg/pen-v0.pickle") in message
    assert not dapg.cache_path("pen").exists()


@needs_files
def test_a_download_is_verified_before_it_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_LEROBOT_HOME", str(tmp_path))
    served = {"data": b"tampered"}
    monkeypatch.setattr(dapg, "urlopen", lambda url, timeout: io.BytesIO(served["data"]))
    with pytest.raises(ValueError, match="not saved"):
        make_oracle({"kind": "dapg", "task": "pen"})
    assert not dapg.cache_path("pen").exists()
    served["data"] = shared("pen").read_bytes()
    oracle = make_oracle({"kind": "dapg", "task": "pen"})
    assert dapg.cache_path("pen").is_file() and oracle.describe()["sha256"] == dapg.SHA256["pen"]


def numpy_forward(net: dapg.DapgNetwork, obs: np.ndarray) -> np.ndarray:
    """The documented mjrl FCNetwork, written out independently of DapgNetwork.__call__."""
    h = (obs.astype(np.float32) - net.in_shift) / (net.in_scale + 1e-8)
    h = np.tanh(net.weights[0] @ h + net.biases[0])
    h = np.tanh(net.weights[1] @ h + net.biases[1])
    return (net.weights[2] @ h + net.biases[2]) * net.out_scale + net.out_shift


@needs_files
@pytest.mark.parametrize("task", ["pen", "relocate"])
def test_the_oracle_acts_with_the_clipped_mean_of_the_network(task):
    oracle = make_oracle({"kind": "dapg", "task": task, "path": str(shared(task))})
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
    assert info["kind"] == "dapg" and info["task"] == task and info["sha256"] == dapg.SHA256[task]


@needs_files
def test_the_relocate_expert_succeeds_which_checks_the_decoded_weights():
    env = AdroitEnv("relocate", cameras=[])
    oracle = make_oracle({"kind": "dapg", "task": "relocate", "path": str(shared("relocate"))})
    env.reset(seed=0)
    oracle.reset(env)
    for _ in range(200):
        info = env.step(oracle.act(env))[-1]
    assert info["is_success"]


@needs_files
def test_an_expert_refuses_the_other_task():
    oracle = make_oracle({"kind": "dapg", "task": "pen", "path": str(shared("pen"))})
    with pytest.raises(ValueError, match="relocate"):
        oracle.reset(AdroitEnv("relocate", cameras=[]))
