"""Loading a checkpoint without running the code a pickle can carry.

A PyTorch checkpoint is a pickle: a plain `torch.load(path)` calls whatever function the file names,
so a checkpoint from someone else can run any command on this machine. Every checkpoint this project
reads (tools/fusionpy/model.py's load_checkpoint, train.py --resume and --init-from, export_weights.py,
plot_learning_curves.py, the tests) goes through `load()`, which accepts tensors and plain containers
only: dict, list, tuple, OrderedDict, str, int, float, bool, None, torch dtypes and sizes.

`torch.load(weights_only=True)` is the first try. torch 1.13 (Debian's) cannot read a Python float
with it (its unpickler lacks the BINFLOAT opcode, "Unsupported operand 71"), and every checkpoint of
train.py holds floats (the config's scales, the history's losses); for those, the same allowlist of
globals (torch's own `_get_allowed_globals`) is enforced by a restricted `pickle.Unpickler`
(`find_class` refuses everything else: the Python documentation's "Restricting Globals"), with
torch's own storage loading around it.
"""

from __future__ import annotations

import pickle
import types

import torch


class CheckpointError(ValueError):
    """A file that is not a checkpoint of tensors and plain containers (or not readable at all)."""


def _allowed_globals() -> dict:
    try:
        from torch._weights_only_unpickler import _get_allowed_globals
    except ImportError:       # torch without it: tensors and containers only
        return {"collections.OrderedDict": __import__("collections").OrderedDict,
                "torch._utils._rebuild_tensor_v2": torch._utils._rebuild_tensor_v2,
                "torch._utils._rebuild_parameter": torch._utils._rebuild_parameter}
    return _get_allowed_globals()


class _RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str):
        full = f"{module}.{name}"
        allowed = _allowed_globals()
        if full in allowed:
            return allowed[full]
        raise pickle.UnpicklingError(f"refused global {full}")


def _restricted_load(file, **kwargs):
    return _RestrictedUnpickler(file, **kwargs).load()


# torch.load(pickle_module=...) takes a module-like object with Unpickler and load (the legacy,
# non-zip format reads its header with load: restricted too).
_restricted_pickle = types.SimpleNamespace(Unpickler=_RestrictedUnpickler, load=_restricted_load,
                                           __name__="restricted_pickle")


def load(path: str) -> dict:
    """The checkpoint at `path` (on the CPU); CheckpointError naming the file and what it found."""
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no such file") from None
    except Exception as first:            # noqa: BLE001 - any failure of the strict reader
        if isinstance(first, IsADirectoryError):
            raise CheckpointError(f"{path}: expected a checkpoint file, found a directory") from None
        if "Unsupported operand 71" not in str(first):
            raise CheckpointError(_refusal(path, first)) from None
        try:   # torch 1.13 and floats: the same allowlist, enforced by find_class
            obj = _load_restricted(path)
        except CheckpointError:
            raise
        except Exception as second:       # noqa: BLE001 - any failure is the same answer
            raise CheckpointError(_refusal(path, second)) from None
    if not isinstance(obj, dict):
        raise CheckpointError(f"{path}: expected a checkpoint dict, found {type(obj).__name__}")
    return obj


def _load_restricted(path: str):
    """torch's zip-format reader with the restricted unpickler. torch 1.13's torch.load ignores its
    pickle_module argument unless weights_only (it resets it to pickle), so this calls the reader
    underneath it (torch.serialization._load, 1.13's private API; torch >= 2.0 never comes here)."""
    ser = torch.serialization
    with open(path, "rb") as f:
        if not ser._is_zipfile(f):
            raise CheckpointError(f"{path}: expected a zip-format checkpoint (torch >= 1.6's torch.save), "
                                  f"found the legacy format, which is not read here")
        with ser._open_zipfile_reader(f) as zf:
            return ser._load(zf, "cpu", _restricted_pickle, encoding="utf-8")


def _refusal(path: str, err: Exception) -> str:
    text = str(err).strip().splitlines()[-1] if str(err).strip() else type(err).__name__
    return (f"{path}: expected a checkpoint of tensors and plain containers (dict, list, tuple, str, "
            f"int, float, bool, None), found something else; it was not loaded, since loading it "
            f"could run code it carries ({text})")
