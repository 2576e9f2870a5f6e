"""A restricted unpickler for the hand_dapg policy files (Rajeswaran et al. 2018, aravindr93/hand_dapg).

The published files are pickles of mjrl's `MLP` holding legacy (torch < 1.6) torch modules, and
unpickling a file runs whatever code it names. We therefore never use `pickle.load` / `torch.load`
on them: a restricted unpickler maps each class the files name to an inert stand-in (anything
else is refused), and the legacy tensor storages are decoded by hand into numpy arrays. The result
is a `DapgNetwork`: `obs -> (obs - in_shift) / (in_scale + 1e-8) -> [Linear -> tanh] x hidden ->
Linear -> * out_scale + out_shift`.
"""

from __future__ import annotations

import io
import os
import pickle
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np

_LEGACY_MAGIC = 0x1950A86A20F9469CFC6C  # torch's legacy serialization header
_STORAGE_DTYPES = {"FloatStorage": np.float32, "DoubleStorage": np.float64, "LongStorage": np.int64,
                   "IntStorage": np.int32}
_NUMPY_DTYPES = {"f4": np.float32, "f8": np.float64, "i4": np.int32, "i8": np.int64}


# ----------------------------------------------------------------------------- inert stand-ins


class _Record:
    """Stands in for mjrl / torch.nn classes: holds the pickled attributes, runs no code."""

    def __setstate__(self, state: Any) -> None:
        if not isinstance(state, dict):
            raise pickle.UnpicklingError(f"unexpected state for {type(self).__name__}")
        self.__dict__.update(state)


class _Dtype(_Record):
    def __init__(self, spec: str, *_):
        if spec not in _NUMPY_DTYPES:
            raise pickle.UnpicklingError(f"numpy dtype '{spec}' is not allowed")
        self.dtype = np.dtype(_NUMPY_DTYPES[spec])

    def __setstate__(self, state: Any) -> None:  # (version, byte order, ...): little-endian only
        if not (isinstance(state, tuple) and len(state) > 1 and state[1] in ("<", "|", "=")):
            raise pickle.UnpicklingError("only little-endian numpy dtypes are allowed")


class _Array(_Record):
    """A numpy array rebuilt from raw bytes (numpy's own __setstate__ is never called)."""

    def __setstate__(self, state: Any) -> None:
        _, shape, dtype, _, raw = state
        if not isinstance(dtype, _Dtype) or not isinstance(raw, bytes):
            raise pickle.UnpicklingError("only plain numeric numpy arrays are allowed")
        self.value = np.frombuffer(raw, dtype.dtype).reshape(shape).copy()


def _reconstruct(cls: Any, *_) -> _Array:
    if cls is not _ARRAY_CLASS:
        raise pickle.UnpicklingError("numpy _reconstruct is allowed for ndarray only")
    return _Array()


def _scalar(dtype: _Dtype, raw: bytes):
    if not isinstance(dtype, _Dtype) or not isinstance(raw, bytes):
        raise pickle.UnpicklingError("only numeric numpy scalars are allowed")
    return np.frombuffer(raw, dtype.dtype, count=1)[0]


_ARRAY_CLASS = object()  # `numpy.ndarray` as the pickle names it: only a marker for _reconstruct
_TORCH_FUNCTIONS = object()  # `torch._C._VariableFunctions`: only a marker for _torch_function


def _torch_function(owner: Any, name: str) -> str:
    """`getattr(torch._C._VariableFunctions, 'tanh')` becomes the string 'tanh'."""
    if owner is not _TORCH_FUNCTIONS or name not in ("tanh", "relu"):
        raise pickle.UnpicklingError("getattr is allowed only for torch.tanh / torch.relu")
    return name


def _no_backend() -> None:
    return None


@dataclass
class _StorageRef:
    key: str
    dtype: type
    size: int


def _load_storage(data: bytes) -> np.ndarray:
    """`torch.storage._load_from_bytes`: one storage in torch's legacy format, decoded by hand.

    The format is 5 pickles (magic, protocol, sys info, the storage's persistent id, its key list)
    followed by the raw data of each key as an int64 element count and the elements.
    """
    stream = io.BytesIO(data)
    magic, protocol, sys_info = (_StorageUnpickler(stream).load() for _ in range(3))
    if magic != _LEGACY_MAGIC or protocol != 1001 or not sys_info.get("little_endian"):
        raise pickle.UnpicklingError("not a little-endian legacy torch storage")
    ref = _StorageUnpickler(stream).load()
    keys = _StorageUnpickler(stream).load()
    if not isinstance(ref, _StorageRef) or keys != [ref.key]:
        raise pickle.UnpicklingError("expected exactly one storage per serialized block")
    count = int.from_bytes(stream.read(8), "little")
    raw = stream.read(count * np.dtype(ref.dtype).itemsize)
    if count != ref.size or len(raw) != count * np.dtype(ref.dtype).itemsize:
        raise pickle.UnpicklingError("truncated legacy torch storage")
    return np.frombuffer(raw, ref.dtype).copy()


def _rebuild_tensor(storage: np.ndarray, offset: int, size: tuple, stride: tuple, *_) -> np.ndarray:
    """`torch._utils._rebuild_tensor_v2` on a numpy storage, with bounds checked before viewing it."""
    if not isinstance(storage, np.ndarray) or len(size) != len(stride) or min(stride, default=0) < 0:
        raise pickle.UnpicklingError("malformed tensor")
    if all(n > 0 for n in size):
        last = offset + sum((n - 1) * s for n, s in zip(size, stride, strict=True))
        if offset < 0 or last >= storage.size:
            raise pickle.UnpicklingError("tensor reaches outside its storage")
    strides = tuple(s * storage.itemsize for s in stride)
    return np.lib.stride_tricks.as_strided(storage[offset:], size, strides).copy()


def _rebuild_parameter(data: np.ndarray, *_) -> np.ndarray:
    return data


# ----------------------------------------------------------------------------- unpicklers

# Every global the DAPG pickles name, and what each becomes; nothing else can be loaded.
_ALLOWED: dict[tuple[str, str], Any] = {
    ("mjrl.policies.gaussian_mlp", "MLP"): _Record,
    ("mjrl.utils.fc_network", "FCNetwork"): _Record,
    ("torch.nn.modules.linear", "Linear"): _Record,
    ("torch.nn.modules.container", "ModuleList"): _Record,
    ("torch.nn.backends.thnn", "_get_thnn_function_backend"): _no_backend,
    ("torch.storage", "_load_from_bytes"): _load_storage,
    ("torch._utils", "_rebuild_tensor_v2"): _rebuild_tensor,
    ("torch._utils", "_rebuild_parameter"): _rebuild_parameter,
    ("torch._C", "_VariableFunctions"): _TORCH_FUNCTIONS,
    ("builtins", "getattr"): _torch_function,
    ("collections", "OrderedDict"): OrderedDict,
    ("numpy", "ndarray"): _ARRAY_CLASS,
    ("numpy", "dtype"): _Dtype,
    ("numpy.core.multiarray", "_reconstruct"): _reconstruct,
    ("numpy.core.multiarray", "scalar"): _scalar,
}


def _refuse(module: str, name: str) -> pickle.UnpicklingError:
    return pickle.UnpicklingError(
        f"Refusing to load '{module}.{name}': not one of the classes a DAPG policy file uses. "
        "The file is not a hand_dapg policy (or it was tampered with)."
    )


class _PolicyUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) not in _ALLOWED:
            raise _refuse(module, name)
        return _ALLOWED[module, name]

    def persistent_load(self, pid: Any) -> Any:
        raise pickle.UnpicklingError("unexpected persistent id in a DAPG policy file")


class _StorageUnpickler(pickle.Unpickler):
    """The pickles inside one legacy storage: only torch storage types, by persistent id."""

    def find_class(self, module: str, name: str) -> Any:
        if module == "torch" and name in _STORAGE_DTYPES:
            return _STORAGE_DTYPES[name]
        raise _refuse(module, name)

    def persistent_load(self, pid: Any) -> _StorageRef:
        ok = isinstance(pid, tuple) and len(pid) == 6 and pid[0] == "storage" and pid[5] is None
        if not ok or pid[1] not in _STORAGE_DTYPES.values() or not isinstance(pid[4], int):
            raise pickle.UnpicklingError(f"unsupported legacy torch storage {pid!r}")
        return _StorageRef(key=str(pid[2]), dtype=pid[1], size=pid[4])


# ----------------------------------------------------------------------------- network


@dataclass
class DapgNetwork:
    weights: list[np.ndarray]  # fc_layers.{i}.weight, (out, in)
    biases: list[np.ndarray]  # fc_layers.{i}.bias
    in_shift: np.ndarray
    in_scale: np.ndarray
    out_shift: np.ndarray
    out_scale: np.ndarray
    nonlinearity: str = "tanh"

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The policy's mean action (float32, like mjrl's torch forward)."""
        act = np.tanh if self.nonlinearity == "tanh" else (lambda x: np.maximum(x, 0))
        out = (np.asarray(obs, np.float32) - self.in_shift) / (self.in_scale + np.float32(1e-8))
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            out = out @ w.T + b
            if i < len(self.weights) - 1:
                out = act(out)
        return out * self.out_scale + self.out_shift


def load_policy_file(path: str | os.PathLike) -> DapgNetwork:
    """Decode a hand_dapg policy pickle with the restricted unpickler (no code from the file runs)."""
    with open(path, "rb") as f:
        policy = _PolicyUnpickler(f).load()
    try:
        model = policy.model
        layers = list(model._modules["fc_layers"]._modules.values())
        net = DapgNetwork(
            weights=[np.asarray(layer._parameters["weight"], np.float32) for layer in layers],
            biases=[np.asarray(layer._parameters["bias"], np.float32) for layer in layers],
            **{k: np.asarray(getattr(model, k), np.float32)
               for k in ("in_shift", "in_scale", "out_shift", "out_scale")},
            nonlinearity=model.nonlinearity,
        )
    except (AttributeError, KeyError, TypeError) as error:
        raise pickle.UnpicklingError(f"{path} does not hold an mjrl MLP policy ({error!r})") from error
    sizes = [net.weights[0].shape[1]] + [w.shape[0] for w in net.weights]
    biases_fit = all(b.shape == (w.shape[0],) for w, b in zip(net.weights, net.biases, strict=True))
    if list(model.layer_sizes) != sizes or not biases_fit:
        raise pickle.UnpicklingError(f"{path}: layer shapes {sizes} do not match {model.layer_sizes}")
    return net
