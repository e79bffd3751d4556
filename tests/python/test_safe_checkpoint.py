"""Checkpoints are read without running what a pickle carries (tools/fusionpy/safe_checkpoint.py).

A malicious checkpoint (a pickle whose __reduce__ calls os.system) is written in every shape torch
can read: zip format with a float before the payload (the path torch 1.13's weights_only cannot take),
zip format without floats, the legacy format, and a bare pickle. Loading it through load_checkpoint,
export_weights.py, train.py --resume and --init-from must refuse it with a message naming the file,
and the payload (creating a marker file) must never run. Real checkpoints, floats included, load.
Run: /usr/bin/python3 -m pytest tests/python
"""

import os
import pickle
import subprocess
import sys

import pytest
import torch

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")
from fusionpy import safe_checkpoint
from fusionpy.model import FusionV1, ModelConfig, load_checkpoint, save_checkpoint


class Payload:
    """Unpickling this runs `touch MARKER`."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def write_malicious(path, marker, shape):
    blob = {"config": {"laser_scale": 0.0125}, "kind": "laser", "state_dict": {}, "x": Payload(marker)}
    if shape == "zip-float-first":
        torch.save(blob, path)
    elif shape == "zip-no-float":
        torch.save({"kind": "laser", "x": Payload(marker)}, path)
    elif shape == "legacy":
        torch.save(blob, path, _use_new_zipfile_serialization=False)
    elif shape == "bare-pickle":
        with open(path, "wb") as f:
            pickle.dump(blob, f)
    else:
        raise ValueError(shape)


SHAPES = ("zip-float-first", "zip-no-float", "legacy", "bare-pickle")


@pytest.fixture
def marker(tmp_path):
    m = tmp_path / "payload_ran"
    yield m
    assert not m.exists(), "the checkpoint's payload ran"


@pytest.mark.parametrize("shape", SHAPES)
def test_load_refuses_a_malicious_checkpoint(tmp_path, marker, shape):
    path = tmp_path / "evil.pt"
    write_malicious(path, marker, shape)
    with pytest.raises(safe_checkpoint.CheckpointError) as err:
        safe_checkpoint.load(str(path))
    assert str(path) in str(err.value)
    with pytest.raises(ValueError):
        load_checkpoint(str(path))


def run_tool(*args):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("shape", ("zip-float-first", "zip-no-float"))
def test_tools_refuse_a_malicious_checkpoint(tmp_path, marker, shape):
    evil = tmp_path / "evil.pt"
    write_malicious(evil, marker, shape)
    r = run_tool(os.path.join(TOOLS, "export_weights.py"), str(evil), str(tmp_path / "out.fwt"))
    assert r.returncode != 0 and str(evil) in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "out.fwt").exists()

    out = tmp_path / "run"
    out.mkdir()
    r = run_tool(os.path.join(TOOLS, "train.py"), "--kind", "laser", "--out", str(out),
                 "--resume", str(evil), "--train", str(tmp_path), "--val", str(tmp_path))
    assert r.returncode != 0 and str(evil) in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_init_from_refuses_a_malicious_checkpoint(tmp_path, marker):
    import train
    evil = tmp_path / "evil.pt"
    write_malicious(evil, marker, "zip-float-first")
    good = tmp_path / "camera.pt"
    save_checkpoint(FusionV1(ModelConfig.tiny(), "camera"), str(good))
    with pytest.raises(SystemExit) as err:
        train.init_from(FusionV1(ModelConfig.tiny(), "fusion"), [str(evil), str(good)])
    assert str(evil) in str(err.value.code)


def test_real_checkpoints_load(tmp_path):
    model = FusionV1(ModelConfig.tiny(), "fusion")
    path = tmp_path / "model.pt"
    save_checkpoint(model, str(path))
    back = load_checkpoint(str(path))
    for k, v in model.state_dict().items():
        assert torch.equal(v, back.state_dict()[k])
    # a train.py-like checkpoint: floats, nested lists, an optimizer state, RNG state bytes
    opt = torch.optim.AdamW(model.parameters(), lr=1e-3)
    model(torch.rand(1, 2, 301), torch.rand(1, 6, 40, 72))[0].sum().backward()
    opt.step()
    blob = {"config": {"laser_scale": 0.0125}, "history": [{"loss": 1.5, "best": True}], "epoch": 3,
            "optimizer": opt.state_dict(), "rng": {"torch": torch.get_rng_state()}, "none": None,
            "tuple": (1, 2.5, "x")}
    torch.save(blob, tmp_path / "train.pt")
    got = safe_checkpoint.load(str(tmp_path / "train.pt"))
    assert got["history"] == blob["history"] and got["tuple"] == blob["tuple"]
    assert torch.equal(got["rng"]["torch"], blob["rng"]["torch"])
    assert got["optimizer"]["param_groups"][0]["lr"] == 1e-3


def test_missing_and_junk_files(tmp_path):
    with pytest.raises(safe_checkpoint.CheckpointError, match="no such file"):
        safe_checkpoint.load(str(tmp_path / "absent.pt"))
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(safe_checkpoint.CheckpointError, match="junk.pt"):
        safe_checkpoint.load(str(junk))
