"""tools/import_weights.py, the inverse of the exporter: a weight file read back into a checkpoint
gives the exported model's logits; --heads wide keeps every threshold of the file and extends each
head past its edges; a file that does not match --config is refused naming the field.
Run: /usr/bin/python3 -m pytest tests/python
"""
import dataclasses
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

import train
from fusionpy.model import MODEL_KINDS, FusionV1, load_checkpoint, save_checkpoint
from make_random_checkpoint import randomize

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")


def run(tool, *args):
    return subprocess.run([sys.executable, os.path.join(TOOLS, tool), *map(str, args)],
                          capture_output=True, text=True)


def inputs(cfg, seed=0):
    g = torch.Generator().manual_seed(seed)
    scans = torch.rand(3, 2, cfg.laser_length, generator=g) * 60 + 1
    images = torch.rand(3, 6, cfg.camera_height, cfg.camera_width, generator=g) * 255   # pixels
    return scans, images


def logits(model, scans, images):
    model.eval()
    with torch.no_grad():
        need_s, need_i = train.uses(model.kind)
        return [t.double().numpy() for t in model(scans if need_s else None, images if need_i else None)]


@pytest.fixture(params=MODEL_KINDS)
def exported(request, tmp_path):
    """A random tiny-channels model with laser BatchNorm and the difference input (both folded at
    export), its BatchNorm statistics moved off 0 / 1, exported in f32."""
    cfg = dataclasses.replace(train.tiny_channels_config(), laser_batchnorm=True, laser_difference_gain=16.0)
    model = FusionV1(cfg, request.param)
    randomize(model, 3)
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d)):
                m.running_mean.uniform_(-0.2, 0.2)
                m.running_var.uniform_(0.5, 2.0)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.1, 0.1)
    save_checkpoint(model, str(tmp_path / "m.pt"))
    r = run("export_weights.py", tmp_path / "m.pt", tmp_path / "m.fwt", "--dtype", "f32")
    assert r.returncode == 0, r.stderr
    return model, tmp_path


def test_the_imported_checkpoint_gives_the_exported_models_logits(exported):
    model, tmp = exported
    r = run("import_weights.py", tmp / "m.fwt", tmp / "back.pt", "--config", "tiny-channels")
    assert r.returncode == 0, r.stderr
    back = load_checkpoint(str(tmp / "back.pt"))
    assert not back.cfg.laser_batchnorm and back.cfg.laser_difference_gain == 0
    scans, images = inputs(model.cfg)
    for want, got in zip(logits(model, scans, images), logits(back, scans, images)):
        assert np.abs(want - got).max() <= 1e-4 * max(1.0, np.abs(want).max())


def test_wide_heads_keep_the_files_thresholds_and_extend_past_both_edges(exported):
    model, tmp = exported
    r = run("import_weights.py", tmp / "m.fwt", tmp / "wide.pt", "--config", "tiny-channels", "--heads", "wide")
    assert r.returncode == 0, r.stderr
    wide = load_checkpoint(str(tmp / "wide.pt"))
    bins = train.head_bins("wide")
    for k, v in bins.items():
        assert math.isclose(getattr(wide.cfg, k), v, abs_tol=1e-12), k
    scans, images = inputs(model.cfg, seed=1)
    (rot, trans), (wrot, wtrans) = logits(model, scans, images), logits(wide, scans, images)
    offset = round((model.cfg.rotation_lo - bins["rotation_lo"]) / bins["rotation_width"])   # 44 bins of 0.1°
    assert offset == 44
    np.testing.assert_allclose(wrot[:, offset:offset + rot.shape[1]], rot, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(wtrans[:, :trans.shape[1]], trans, rtol=1e-4, atol=1e-4)
    # beyond the edges each new threshold's logit falls by at least the minimum step a threshold
    assert (np.diff(wtrans[:, trans.shape[1] - 1:], axis=1) <= -0.1 + 1e-4).all()
    assert (np.diff(wrot[:, offset + rot.shape[1] - 1:], axis=1) <= -0.1 + 1e-4).all()
    assert (np.diff(wrot[:, :offset + 1], axis=1) <= -0.1 + 1e-4).all()


def test_a_file_of_another_config_is_refused_naming_the_field(exported):
    model, tmp = exported
    r = run("import_weights.py", tmp / "m.fwt", tmp / "x.pt", "--config", "paper")
    assert r.returncode != 0
    field = "camera_convs" if model.kind == "camera" else "laser_convs"
    assert field in r.stderr and "expected" in r.stderr and "found" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp / "x.pt").exists()
