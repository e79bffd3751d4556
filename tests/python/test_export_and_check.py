"""The exporter (tools/export_weights.py) and the independent checker (tools/check_weight_file.py):
an exported tiny model is valid and its golden logits match the checker's own numpy forward pass;
a corrupted file is refused naming the field; both follow weight_layout.def.
Run: /usr/bin/python3 -m pytest tests/python
"""
import os
import subprocess
import sys
import zlib

import pytest
import torch

from fusionpy import weight_layout
from fusionpy.model import MODEL_KINDS, FusionV1, ModelConfig, save_checkpoint
from make_random_checkpoint import randomize

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")


def run(tool, *args):
    return subprocess.run([sys.executable, os.path.join(TOOLS, tool), *map(str, args)],
                          capture_output=True, text=True)


@pytest.fixture(params=MODEL_KINDS)
def exported(request, tmp_path):
    model = FusionV1(ModelConfig.tiny(), request.param)
    randomize(model, 5)
    save_checkpoint(model, str(tmp_path / "m.pt"))
    r = run("export_weights.py", tmp_path / "m.pt", tmp_path / "m.fwt", "--golden", tmp_path / "g.bin",
            "--golden-cases", 2)
    assert r.returncode == 0, r.stderr
    return tmp_path / "m.fwt", tmp_path / "g.bin"


def test_an_exported_model_is_valid_and_its_golden_matches(exported):
    fwt, golden = exported
    r = run("check_weight_file.py", fwt, "--golden", golden)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "forward vs golden logits" in r.stdout and r.stdout.rstrip().endswith("OK")


def set_bytes(offset, value):
    def change(data):
        data[offset] = value
    return change


def set_field(name, value):
    def change(data):
        weight_layout.pack(data, weight_layout.HEADER[name], value)
    return change


@pytest.mark.parametrize("field, change", [
    ("dims", set_bytes(weight_layout.CONSTANTS["header_bytes"] + weight_layout.ENTRY["dims"].offset, 7)),
    ("reserved bytes [140, 144)", set_bytes(141, 1)),
    ("rotation_width (offset 128): expected finite and > 0", set_field("rotation_width", 0.0)),
    ("data_offset (offset 40): expected a multiple of 64", set_field("data_offset", 1000)),
    # int8 ranges with lo > 0 (conv1): a camera model names the pair, a laser model the field
    ("camera_activation_ranges", set_field("camera_activation_ranges", [0.1, 1.0] * 8)),
    ("reserved bytes [424, 488) (format_version 1", lambda d: (set_field("format_version", 1)(d),
                                                               set_field("camera_activation_ranges", [-1.0, 1.0] * 8)(d))),
])
def test_a_corrupted_file_is_refused_naming_the_field(exported, field, change):
    fwt, _ = exported
    data = bytearray(fwt.read_bytes())
    change(data)
    crc_from = weight_layout.HEADER["checksum"].end     # a valid checksum: the field check must catch it
    weight_layout.pack(data, weight_layout.HEADER["checksum"], zlib.crc32(bytes(data[crc_from:])) & 0xFFFFFFFF)
    fwt.write_bytes(bytes(data))
    r = run("check_weight_file.py", fwt)
    assert r.returncode != 0
    assert field in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_the_layout_is_the_documented_one():
    h, e, c = weight_layout.HEADER, weight_layout.ENTRY, weight_layout.CONSTANTS
    assert (c["header_bytes"], c["entry_bytes"], c["alignment"], c["format_version"]) == (512, 96, 64, 2)
    assert c["oldest_format_version"] == 1
    assert weight_layout.reserved_ranges() == [(140, 144), (488, 512)]
    assert (h["camera_activation_ranges"].offset, h["camera_activation_ranges"].end) == (424, 488)
    assert (h["laser_convs"].offset, h["laser_convs"].end) == (160, 280)
    assert (h["camera_convs"].offset, h["camera_convs"].end) == (280, 424)
    assert [e[k].offset for k in ("name", "dtype", "ndim", "dims", "offset", "nbytes")] == [0, 56, 60, 64, 80, 88]
    assert e["nbytes"].end == c["entry_bytes"]


def test_calibrate_stores_the_ranges_the_unfolded_model_measures(tmp_path):
    """--calibrate (int8): the 16 header floats are, per conv1..conv5_1 output, the widest over the
    pairs of each pair's 0.01 % / 99.99 % quantiles, measured here on the unfolded PyTorch model
    (BatchNorm not folded) in float64 with forward hooks: an independent path to the same numbers."""
    import numpy as np
    import train_caches
    from fusionpy.model import CAMERA_LAYER_NAMES
    from train import CONFIGS
    cfg = CONFIGS["tiny-channels"]()                                    # caches hold 416 x 128 images
    train_caches.write_cache(str(tmp_path / "cache"), "00", 6, 3)        # 5 pairs
    model = FusionV1(cfg, "camera")
    randomize(model, 5)
    save_checkpoint(model, str(tmp_path / "m.pt"))
    r = run("export_weights.py", tmp_path / "m.pt", tmp_path / "m.fwt", "--calibrate", tmp_path / "cache",
            "--calibrate-pairs", 3)
    assert r.returncode == 0, r.stderr
    assert "int8 calibration on 3 pairs" in r.stdout
    data = (tmp_path / "m.fwt").read_bytes()
    stored = weight_layout.unpack(data, weight_layout.HEADER["camera_activation_ranges"])
    assert run("check_weight_file.py", "--quiet", tmp_path / "m.fwt").returncode == 0

    images = np.fromfile(tmp_path / "cache" / "images.u8", np.uint8).reshape(6, cfg.camera_height, cfg.camera_width, 3)
    net = model.double().eval()
    outputs = {}
    hooks = [getattr(net.camera, n).register_forward_hook(lambda m, i, o, n=n: outputs.__setitem__(n, o))
             for n in CAMERA_LAYER_NAMES[:8]]
    lo, hi = np.zeros(8), np.zeros(8)
    with torch.no_grad():
        for row in (0, 2, 4):                                           # 3 pairs evenly spaced over 5
            pair = torch.from_numpy(images[row:row + 2].astype(np.float64))   # [2, H, W, 3]
            net.camera(pair.permute(0, 3, 1, 2).reshape(1, 6, cfg.camera_height, cfg.camera_width))
            for i, n in enumerate(CAMERA_LAYER_NAMES[:8]):
                q = np.quantile(outputs[n].numpy().ravel(), [1e-4, 1 - 1e-4])
                lo[i], hi[i] = min(lo[i], q[0]), max(hi[i], q[1])
    for h in hooks:
        h.remove()
    expected = np.stack([lo, hi], 1).ravel()
    assert np.allclose(stored, expected, rtol=1e-5, atol=1e-6), (stored, expected)
    assert all(stored[2 * i] <= 0 < stored[2 * i + 1] for i in range(8))

    # A laser model has nothing to calibrate; a cache without images cannot calibrate.
    laser = FusionV1(cfg, "laser")
    randomize(laser, 5)
    save_checkpoint(laser, str(tmp_path / "l.pt"))
    r = run("export_weights.py", tmp_path / "l.pt", tmp_path / "l.fwt", "--calibrate", tmp_path / "cache")
    assert r.returncode != 0 and "a laser model has no camera convolutions" in r.stderr
    r = run("export_weights.py", tmp_path / "m.pt", tmp_path / "x.fwt", "--calibrate", tmp_path / "nothing")
    assert r.returncode != 0 and "--calibrate" in r.stderr and "Traceback" not in r.stderr
