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
    assert (c["header_bytes"], c["entry_bytes"], c["alignment"], c["format_version"]) == (512, 96, 64, 1)
    assert weight_layout.reserved_ranges() == [(140, 144), (424, 512)]
    assert (h["laser_convs"].offset, h["laser_convs"].end) == (160, 280)
    assert (h["camera_convs"].offset, h["camera_convs"].end) == (280, 424)
    assert [e[k].offset for k in ("name", "dtype", "ndim", "dims", "offset", "nbytes")] == [0, 56, 60, 64, 80, 88]
    assert e["nbytes"].end == c["entry_bytes"]
