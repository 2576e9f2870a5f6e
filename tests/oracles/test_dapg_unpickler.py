"""The restricted unpickler decodes the published DAPG files and refuses anything else."""

import io
import os
import pickle
import pickletools

import numpy as np
import pytest
from support import dapg_file

from lfs_lerobot.oracles import dapg_unpickler


class Evil:
    def __reduce__(self):
        return os.system, ("echo pwned",)


@pytest.mark.parametrize(("task", "sizes"), [("pen", [45, 64, 64, 24]), ("relocate", [39, 32, 32, 30])])
def test_restricted_unpickler_loads_the_published_policies(task, sizes):
    net = dapg_unpickler.load_policy_file(dapg_file(task))
    assert [net.weights[0].shape[1]] + [w.shape[0] for w in net.weights] == sizes
    assert net.nonlinearity == "tanh"
    assert all(w.dtype == np.float32 and np.isfinite(w).all() for w in net.weights)
    assert net.in_shift.shape == net.in_scale.shape == (sizes[0],)
    assert net.out_shift.shape == net.out_scale.shape == (sizes[-1],)


def test_the_file_names_only_allow_listed_globals():
    """What pickletools sees in the file is exactly what the allow-list covers."""
    named = set()
    for op, arg, _ in pickletools.genops(dapg_file("pen").read_bytes()):
        if op.name == "GLOBAL":
            named.add(tuple(arg.split(" ")))
    assert named <= set(dapg_unpickler._ALLOWED)
    assert ("torch.storage", "_load_from_bytes") in named  # legacy storages, decoded by hand


@pytest.mark.parametrize("payload", [pickle.dumps(Evil(), protocol=2), pickle.dumps(Evil(), protocol=4),
                                     b"cos\nsystem\n(S'echo pwned'\ntR."])
def test_a_pickle_naming_anything_else_is_refused(tmp_path, payload):
    path = tmp_path / "evil.pickle"
    path.write_bytes(payload)
    with pytest.raises(pickle.UnpicklingError, match=r"Refusing to load '(os|posix)\.system'"):
        dapg_unpickler.load_policy_file(path)


def test_a_storage_naming_anything_else_is_refused():
    with pytest.raises(pickle.UnpicklingError, match="Refusing"):
        dapg_unpickler._StorageUnpickler(io.BytesIO(pickle.dumps(Evil(), protocol=2))).load()
