"""tools/terrain_free_fallback.py on synthetic caches (tests/train_caches.py): the frames of a
terrain-free cache without their three rings take the layer cache's rows, the others stay, a second
run changes nothing, and caches of another world or of the wrong kind are refused.
Run: /usr/bin/python3 -m pytest tests/python
"""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import train_caches

TOOL = os.path.join(os.path.dirname(__file__), "..", "..", "tools", "terrain_free_fallback.py")
FRAME_DTYPE = [("layer", "<i4"), ("rings", "<u4"), ("points", "<u4"), ("bins_filled", "<u4"), ("layer_elevation_deg", "<f4")]


def run(*args):
    return subprocess.run([sys.executable, TOOL, *args], capture_output=True, text=True)


@pytest.fixture
def caches(tmp_path):
    layer, tf = str(tmp_path / "layer"), str(tmp_path / "tf")
    train_caches.write_cache(layer, "00", 9, 1)
    train_caches.write_cache(tf, "00", 9, 1)
    # The terrain-free cache: other scans, three rings found but in frames 2 and 6, layer 1.
    scans = np.fromfile(f"{tf}/scans.f32", "<f4").reshape(9, -1) * 0.5
    scans.tofile(f"{tf}/scans.f32")
    frames = np.fromfile(f"{tf}/frames.bin", FRAME_DTYPE)
    frames["layer"], frames["rings"] = 1, 3
    frames["rings"][[2, 6]] = [2, 1]
    frames["layer"][[4, 6]] = -1  # frame 4: three rings, written without a layer (mixed or cropped)
    frames.tofile(f"{tf}/frames.bin")
    meta = json.load(open(f"{tf}/meta.json"))
    meta["laser"].update(scan="terrain_free", layer=1, frames_without_layer=1)
    json.dump(meta, open(f"{tf}/meta.json", "w"))
    return tf, layer


def test_frames_without_their_rings_take_the_layer_caches_rows(caches):
    tf, layer = caches
    before = np.fromfile(f"{tf}/scans.f32", "<f4").reshape(9, -1).copy()
    r = run(tf, layer)
    assert r.returncode == 0, r.stderr
    assert "3 of 9 frames without their three rings or their layer" in r.stdout
    scans = np.fromfile(f"{tf}/scans.f32", "<f4").reshape(9, -1)
    layer_scans = np.fromfile(f"{layer}/scans.f32", "<f4").reshape(9, -1)
    for i in range(9):
        assert np.array_equal(scans[i], layer_scans[i] if i in (2, 4, 6) else before[i]), i
    frames = np.fromfile(f"{tf}/frames.bin", FRAME_DTYPE)
    assert frames["layer"].tolist() == [1, 1, 11, 1, 11, 1, 11, 1, 1]
    meta = json.load(open(f"{tf}/meta.json"))
    assert meta["laser"]["frames_from_layer_cache"] == 3
    assert meta["laser"]["frames_without_layer"] == 0
    assert meta["laser"]["layers_used"] == {"1": 6, "11": 3}
    # Again: nothing changes.
    files = {f: open(os.path.join(tf, f), "rb").read() for f in ("scans.f32", "frames.bin", "meta.json")}
    assert run(tf, layer).returncode == 0
    assert files == {f: open(os.path.join(tf, f), "rb").read() for f in files}


def test_another_world_or_the_wrong_caches_are_refused(caches, tmp_path):
    tf, layer = caches
    other = str(tmp_path / "other")
    train_caches.write_cache(other, "00", 9, 2)  # the same length, another trajectory
    r = run(tf, other)
    assert r.returncode == 1 and "poses.f64: expected the same bytes as" in r.stderr
    short = str(tmp_path / "short")
    train_caches.write_cache(short, "00", 7, 1)
    r = run(tf, short)
    assert r.returncode == 1 and "field frames: expected 9" in r.stderr
    r = run(layer, layer)
    assert r.returncode == 1 and "field laser: expected scan \"terrain_free\" and layer 1" in r.stderr
    r = run(tf, tf)
    assert r.returncode == 1 and "field laser.scan: expected \"layer\", found 'terrain_free'" in r.stderr
