"""tools/recalibrate_batchnorm.py: a model's BatchNorm running statistics are re-estimated over
training batches, and nothing else changes. On a randomised CNN-Laser with running statistics set to
nonsense, one batch holding every pair of a synthetic cache must give bn1 exactly the mean and the
unbiased variance of conv1's output over that batch, computed here independently. Every other tensor
stays bit for bit, and bad input stops it with an error that names the problem.
Run: /usr/bin/python3 -m pytest tests/python
"""
import dataclasses
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from fusionpy.model import FusionV1, ModelConfig, save_checkpoint
from make_random_checkpoint import randomize
from train_caches import write_cache

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")


def run(*args):
    return subprocess.run([sys.executable, os.path.join(TOOLS, "recalibrate_batchnorm.py"), *map(str, args)],
                          capture_output=True, text=True)


@pytest.fixture
def laser_run(tmp_path):
    cfg = dataclasses.replace(ModelConfig(), laser_batchnorm=True, laser_difference_gain=16.0)   # the recipe's
    model = FusionV1(cfg, "laser")
    randomize(model, 3)
    for i in range(1, 7):                          # stale statistics, far from the batch's
        bn = getattr(model.laser, f"bn{i}")
        bn.running_mean.fill_(5.0)
        bn.running_var.fill_(9.0)
    save_checkpoint(model, str(tmp_path / "in.pt"))
    write_cache(str(tmp_path / "c00"), "00", 9, 1)  # 9 frames: 8 pairs at stride 1
    return model, tmp_path


def test_one_batch_of_every_pair_gives_its_exact_statistics(laser_run):
    model, d = laser_run
    r = run(d / "in.pt", d / "out.pt", "--train", d / "c00", "--batches", 1, "--batch-size", 8, "--strides", 1)
    assert r.returncode == 0, r.stderr
    assert "6 BatchNorm layers re-estimated over 1 batches of 8 from 8 pairs" in r.stdout
    out = torch.load(str(d / "out.pt"))
    # conv1's output over the batch, by hand: scans (frame i, i + 1), scaled, difference input.
    scans = np.fromfile(str(d / "c00" / "scans.f32"), "<f4").reshape(9, 3601)
    pairs = torch.from_numpy(np.stack([scans[:-1], scans[1:]], axis=1))          # [8, 2, 3601]
    lz = model.laser
    x = pairs * lz.scale
    x = torch.stack((x[:, 0], lz.difference_gain * (x[:, 1] - x[:, 0])), dim=1)
    with torch.no_grad():
        y = lz.conv1(x).double()                                                 # [8, 32, 3601]
    mean = y.mean(dim=(0, 2))
    var = y.var(dim=(0, 2), unbiased=True)
    sd = out["state_dict"]
    assert torch.allclose(sd["laser.bn1.running_mean"].double(), mean, rtol=1e-4, atol=1e-4)
    assert torch.allclose(sd["laser.bn1.running_var"].double(), var, rtol=1e-4, atol=1e-4)
    for i in range(2, 7):                           # the deeper layers moved off the stale values too
        assert not torch.allclose(sd[f"laser.bn{i}.running_mean"], torch.full_like(sd[f"laser.bn{i}.running_mean"], 5.0))
    before = model.state_dict()
    for k, v in before.items():                     # every weight and bias as it was
        if ".bn" in k and ("running" in k or "num_batches" in k):
            continue
        assert torch.equal(sd[k], v), k
    assert out["kind"] == "laser" and out["batchnorm_recalibration"]["batches"] == 1


def test_bad_input_is_refused_with_a_clear_error(laser_run, tmp_path):
    _, d = laser_run
    r = run(d / "in.pt", d / "in.pt", "--train", d / "c00")
    assert r.returncode == 1 and "expected a new file" in r.stderr
    r = run(d / "in.pt", d / "out.pt", "--train", d / "nope")
    assert r.returncode == 1 and "--train" in r.stderr and "nope" in r.stderr
    r = run(d / "in.pt", d / "out.pt", "--train", d / "c00", "--batch-size", 1)
    assert r.returncode == 1 and "--batch-size" in r.stderr
    plain = FusionV1(ModelConfig(), "laser")        # no BatchNorm to re-estimate
    save_checkpoint(plain, str(tmp_path / "plain.pt"))
    r = run(tmp_path / "plain.pt", d / "out.pt", "--train", d / "c00")
    assert r.returncode == 1 and "expected a model with BatchNorm layers" in r.stderr
    assert not (d / "out.pt").exists()
