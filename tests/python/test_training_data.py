"""The training cache reader and augmentation (fusionpy.training_data) on synthetic caches
(tests/train_caches.py): strides against the integrated poses, mirroring, and a bad cache refused.
Run: /usr/bin/python3 -m pytest tests/python
"""
import json
import math

import numpy as np
import pytest

import train_caches
from fusionpy import training_data as td
from train import CONFIGS


@pytest.fixture
def cache(tmp_path):
    train_caches.write_cache(str(tmp_path / "c00"), "00", 17, 1)
    return str(tmp_path / "c00")


def test_strides_follow_the_integrated_poses(cache):
    cfg = CONFIGS["tiny-channels"]()
    c = td.open_cache(cache, True, True, cfg)
    s = td.PairSet([c], True, True)
    with pytest.raises(td.CacheError, match="stride 0"):
        s.augment((0, 1), True, cfg)
    s.augment((1, 2), True, cfg)
    assert len(s) == 16 + 15
    one = s.stride == 1
    assert np.allclose(s.delta_d[one], c.pairs["delta_d"], atol=1e-9)
    assert np.allclose(s.delta_theta[one], c.pairs["delta_theta"], atol=1e-9)
    assert (s.translation_class[one] == c.pairs["translation_class"]).all()
    assert (s.rotation_class[one] == c.pairs["rotation_class"]).all()
    for two in np.flatnonzero(s.stride == 2):       # two steps of the docs/spec.md §7 integration
        i = int(s.pair_index[two])
        dd, dt = c.pairs["delta_d"][i:i + 2], c.pairs["delta_theta"][i:i + 2]
        x = dd[0] * math.sin(dt[0] / 2) + dd[1] * math.sin(dt[0] + dt[1] / 2)
        z = dd[0] * math.cos(dt[0] / 2) + dd[1] * math.cos(dt[0] + dt[1] / 2)
        assert abs(s.delta_d[two] - math.hypot(x, z)) < 1e-9
        assert abs(s.delta_theta[two] - dt.sum()) < 1e-9


def test_mirroring_flips_scans_images_and_heading(cache):
    cfg = CONFIGS["tiny-channels"]()
    c = td.open_cache(cache, True, True, cfg)
    s = td.PairSet([c], True, True)
    s.augment((1,), True, cfg)
    pos = np.array([4])
    plain, mirrored = s.batch(pos), s.batch(pos, np.array([True]))
    assert np.array_equal(mirrored["scans"][0], plain["scans"][0][:, ::-1])
    assert np.array_equal(mirrored["images"][0], plain["images"][0][:, :, ::-1])
    assert mirrored["delta_theta"][0] == -plain["delta_theta"][0]
    assert mirrored["delta_d"][0] == plain["delta_d"][0]
    want = min(max(math.floor((-plain["delta_theta"][0] - cfg.rotation_lo) / cfg.rotation_width), 0),
               cfg.rotation_classes - 1)
    assert mirrored["rotation_class"][0] == want


def set_translation_bins(cache, **fields):
    with open(f"{cache}/meta.json") as fh:
        meta = json.load(fh)
    meta["classes"]["translation"].update(fields)
    with open(f"{cache}/meta.json", "w") as fh:
        json.dump(meta, fh)


def test_a_cache_of_other_bins_gets_the_models_classes_from_its_true_motion(cache):
    import dataclasses
    from train import head_bins
    set_translation_bins(cache, width=0.02, classes=135)      # as if prepared for coarser bins
    cfg = dataclasses.replace(CONFIGS["tiny-channels"](), **head_bins("wide"))
    c = td.open_cache(cache, True, False, cfg)
    d, th = c.pairs["delta_d"], c.pairs["delta_theta"]
    assert (c.pairs["translation_class"] == np.clip(np.floor(d / 0.01), 0, 399)).all()
    assert (c.pairs["rotation_class"] == np.clip(np.floor((th - math.radians(-10)) / math.radians(0.1)), 0, 199)).all()
    assert c.pairs["translation_class"].max() > 0


def test_a_cache_with_invalid_bins_is_refused_naming_the_field(cache):
    set_translation_bins(cache, width=0.0)
    with pytest.raises(td.CacheError, match=r"meta.json: field classes.translation: expected .* found"):
        td.open_cache(cache, True, False, CONFIGS["tiny-channels"]())


def set_laser_scan(cache_dir, scan):
    path = f"{cache_dir}/meta.json"
    with open(path) as fh:
        meta = json.load(fh)
    meta["laser"]["scan"] = scan
    with open(path, "w") as fh:
        json.dump(meta, fh)


def test_the_laser_scan_of_a_cache_is_read_and_a_bad_one_refused(cache):
    assert td.open_cache(cache, True, False).scan == "layer"  # a cache written before the field
    set_laser_scan(cache, "terrain_free")
    assert td.open_cache(cache, True, False).scan == "terrain_free"
    set_laser_scan(cache, "obstacles")
    with pytest.raises(td.CacheError, match=r"meta.json: field laser.scan: expected \"layer\" or \"terrain_free\", found 'obstacles'"):
        td.open_cache(cache, True, False)
