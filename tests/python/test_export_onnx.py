"""tools/export_onnx.py (the ONNX Runtime peer's model): for every kind, with the training recipe's
laser branch (BatchNorm with non-trivial statistics, the difference input), the folded network equals
the checkpoint's forward pass, and an ONNX file with the engine's input names is written. ONNX
Runtime itself is a benchmark peer only (bench/compare_peers.sh), never needed by the tests.
Run: /usr/bin/python3 -m pytest tests/python
"""

import dataclasses
import os
import subprocess
import sys

import pytest
import torch

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")
from export_onnx import FoldedNetwork, example_inputs
from fusionpy.model import FusionV1, ModelConfig, save_checkpoint


def recipe_model(kind):
    torch.manual_seed(3)
    cfg = dataclasses.replace(ModelConfig.tiny(), laser_batchnorm=True, laser_difference_gain=16.0)
    model = FusionV1(cfg, kind)
    with torch.no_grad():                      # non-trivial BatchNorm statistics
        for name, m in model.named_modules():
            if isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d)):
                m.running_mean.uniform_(-0.5, 0.5)
                m.running_var.uniform_(0.5, 2.0)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
    return model.eval()


@pytest.mark.parametrize("kind", ["fusion", "laser", "camera"])
def test_folded_network_equals_the_checkpoint(kind):
    model = recipe_model(kind)
    folded = FoldedNetwork(model, "test").eval()
    inputs = example_inputs(model, seed=1)
    with torch.no_grad():
        want = model(*inputs) if kind != "camera" else model(None, inputs[0])
        got = folded(*inputs)
    scale = max(float(w.abs().max()) for w in want)
    for a, b in zip(got, want):
        assert float((a - b).abs().max()) <= 1e-5 * scale


def test_export_writes_an_onnx_file(tmp_path):
    save_checkpoint(recipe_model("fusion"), str(tmp_path / "m.pt"))
    r = subprocess.run([sys.executable, os.path.join(TOOLS, "export_onnx.py"), str(tmp_path / "m.pt"),
                        str(tmp_path / "m.onnx")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    data = (tmp_path / "m.onnx").read_bytes()
    assert len(data) > 1000 and b"scans" in data and b"images" in data and b"translation_logits" in data
