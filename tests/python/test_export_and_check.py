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
    assert (c["header_bytes"], c["entry_bytes"], c["alignment"], c["format_version"]) == (512, 96, 64, 3)
    assert c["oldest_format_version"] == 1
    assert weight_layout.reserved_ranges() == [(140, 144), (492, 512)]
    assert (h["translation_prior"].offset, h["translation_prior"].end) == (488, 492)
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


def test_translation_prior_stores_the_training_label_histogram(tmp_path):
    """--translation-prior (format 3): head_translation.log_prior is the log of the Δd-class
    histogram of the caches' pairs at the given strides (counted here independently from the
    poses), add-one smoothed and mixed with the uniform distribution; the header flag is 1 and the
    checker accepts the file and refuses a corrupted prior."""
    import math
    import numpy as np
    import train_caches
    cfg = ModelConfig.tiny()
    train_caches.write_cache(str(tmp_path / "cache"), "00", 30, 4)      # 29 pairs at stride 1, 28 at 2
    model = FusionV1(cfg, "laser")
    randomize(model, 5)
    save_checkpoint(model, str(tmp_path / "m.pt"))
    r = run("export_weights.py", tmp_path / "m.pt", tmp_path / "m.fwt", "--translation-prior", tmp_path / "cache",
            "--prior-strides", 1, 2, "--prior-uniform-mix", 0.1)
    assert r.returncode == 0, r.stderr
    assert "translation prior: 57 pairs of 1 caches at strides 1 2" in r.stdout
    data = bytearray((tmp_path / "m.fwt").read_bytes())
    assert weight_layout.unpack(data, weight_layout.HEADER["translation_prior"]) == 1
    assert run("check_weight_file.py", "--quiet", tmp_path / "m.fwt").returncode == 0

    poses = np.fromfile(tmp_path / "cache" / "poses.f64", "<f8").reshape(30, 3, 4)
    counts = np.zeros(cfg.translation_classes)
    for s in (1, 2):
        for i in range(30 - s):
            a, b = poses[i], poses[i + s]
            rel = a[:, :3].T @ (b[:, 3] - a[:, 3])
            d = math.hypot(rel[0], rel[2])
            counts[min(int(math.floor((d - cfg.translation_lo) / cfg.translation_width)), cfg.translation_classes - 1)] += 1
    counts[-1] = counts[-2]                                              # the top class holds the tail
    expected = np.log(0.9 * (counts + 1) / (counts + 1).sum() + 0.1 / cfg.translation_classes)
    n = weight_layout.unpack(data, weight_layout.HEADER["tensor_count"])
    entries = {}
    for i in range(n):
        base = weight_layout.CONSTANTS["header_bytes"] + weight_layout.CONSTANTS["entry_bytes"] * i
        name = weight_layout.unpack(data, weight_layout.ENTRY["name"], base).rstrip(b"\0").decode()
        entries[name] = (weight_layout.unpack(data, weight_layout.ENTRY["offset"], base),
                         weight_layout.unpack(data, weight_layout.ENTRY["nbytes"], base))
    off, nbytes = entries["head_translation.log_prior"]
    stored = np.frombuffer(bytes(data[off:off + nbytes]), "<f4")
    assert np.allclose(stored, expected, rtol=1e-6, atol=1e-6)

    # A positive log probability is refused by the checker, naming the tensor.
    data[off:off + 4] = np.float32(0.5).tobytes()
    weight_layout.pack(data, weight_layout.HEADER["checksum"], zlib.crc32(bytes(data[16:])) & 0xFFFFFFFF)
    (tmp_path / "bad.fwt").write_bytes(bytes(data))
    r = run("check_weight_file.py", tmp_path / "bad.fwt")
    assert r.returncode != 0 and "head_translation.log_prior" in r.stdout + r.stderr
    # A cache that does not exist is refused with the option's name, no traceback.
    r = run("export_weights.py", tmp_path / "m.pt", tmp_path / "x.fwt", "--translation-prior", tmp_path / "nothing")
    assert r.returncode != 0 and "--translation-prior" in r.stderr and "Traceback" not in r.stderr
