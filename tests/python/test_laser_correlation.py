"""fusion-v2's correlation trunk (tools/fusionpy/model.py, docs/fusion-v2-proposal.md), PyTorch side only:
`correlation1d` against a naive loop (circular shifts, both signs, the 1/C normalisation), the trunk's
shapes and config checks, and the exporter refusing it (the engine has no correlation kernel).
Run: /usr/bin/python3 -m pytest tests/python
"""

import dataclasses
import os
import subprocess
import sys

import pytest
import torch

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")
from fusionpy.model import FusionV1, LaserCNN, ModelConfig, correlation1d, save_checkpoint


def naive_correlation(a, b, radius):
    batch, channels, length = a.shape
    out = torch.zeros(batch, 2 * radius + 1, length, dtype=torch.float64)
    for n in range(batch):
        for j in range(2 * radius + 1):
            for pos in range(length):
                q = (pos + j - radius) % length
                out[n, j, pos] = sum(float(a[n, c, pos]) * float(b[n, c, q]) for c in range(channels)) / channels
    return out


@pytest.mark.parametrize("radius,length", [(1, 5), (3, 9), (4, 9)])
def test_correlation1d_matches_the_naive_loop(radius, length):
    g = torch.Generator().manual_seed(radius * 10 + length)
    a = torch.randn(2, 3, length, generator=g, dtype=torch.float64)
    b = torch.randn(2, 3, length, generator=g, dtype=torch.float64)
    got = correlation1d(a, b, radius)
    assert got.shape == (2, 2 * radius + 1, length)
    assert torch.allclose(got, naive_correlation(a, b, radius), atol=1e-12)


def test_a_shifted_scan_peaks_at_its_shift():
    a = torch.zeros(1, 1, 20, dtype=torch.float64)
    a[0, 0, 7] = 1.0
    b = torch.roll(a, shifts=3, dims=2)          # b[l + 3] = a[l]
    c = correlation1d(a, b, 4)[0, :, 7]
    assert int(torch.argmax(c)) - 4 == 3


def tiny_correlation_config(radius=2):
    return dataclasses.replace(ModelConfig.tiny(), laser_batchnorm=True, laser_correlation=radius)


def test_trunk_shapes_and_config_checks():
    cfg = tiny_correlation_config()
    cfg.validate()
    laser = LaserCNN(cfg)
    assert laser.conv1.in_channels == 1
    assert laser.conv3.in_channels == cfg.laser_convs[1][0] + 5
    assert laser(torch.rand(3, 2, cfg.laser_length) * 80).shape == (3, cfg.laser_features)
    with pytest.raises(ValueError, match="laser_correlation"):
        dataclasses.replace(cfg, laser_difference_gain=16.0).validate()
    with pytest.raises(ValueError, match="laser_correlation"):
        dataclasses.replace(cfg, laser_correlation=1000).validate()


def test_export_refuses_the_correlation_trunk(tmp_path):
    model = FusionV1(tiny_correlation_config(), "laser")
    save_checkpoint(model, str(tmp_path / "v2.pt"))
    r = subprocess.run([sys.executable, os.path.join(TOOLS, "export_weights.py"), str(tmp_path / "v2.pt"),
                        str(tmp_path / "v2.fwt")], capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and "laser_correlation" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "v2.fwt").exists()
