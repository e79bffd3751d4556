"""docs/spec.md §6's ordinal classes, targets and decoding (fusionpy.ordinal, fusionpy.model): the same
edges as the C++ test_ordinal.cpp, and the round trip value -> class -> targets -> decoded value.
Run: /usr/bin/python3 -m pytest tests/python
"""
import math

import numpy as np
import torch

from fusionpy import ordinal
from fusionpy.model import ModelConfig, bins, classes_from_values, decode, decode_hard, decode_soft, ordinal_targets


def test_class_edges_match_the_cpp_tests():
    cfg = ModelConfig.paper()
    t, r = bins(cfg, "translation"), bins(cfg, "rotation")
    assert ordinal.classes_from_values(0.0, *t) == 0
    assert ordinal.classes_from_values(0.015, *t) == 1
    assert ordinal.classes_from_values(2.739, *t) == 269          # clamped (KITTI 01's largest step)
    assert ordinal.classes_from_values(-1.0, *t) == 0
    assert ordinal.classes_from_values(0.0, *r) == 56              # zero rotation: the edge of bin 56
    assert ordinal.classes_from_values(-1e-9, *r) == 55
    assert ordinal.classes_from_values(math.radians(9.0), *r) == 111


def test_the_model_and_the_data_use_one_formula():
    values = np.linspace(-0.2, 3.0, 997)
    t = bins(ModelConfig.paper(), "translation")
    assert np.array_equal(classes_from_values(torch.tensor(values), *t).numpy(),
                          ordinal.classes_from_values(values, *t))


def test_targets_are_a_staircase():
    classes = torch.tensor([0, 3, 9])
    tg = ordinal_targets(classes, 10)                              # [3, 9]
    assert tg.shape == (3, 9)
    assert tg.sum(dim=1).tolist() == [0, 3, 9]
    assert (tg[1] == torch.tensor([1, 1, 1, 0, 0, 0, 0, 0, 0.])).all()


def test_confident_logits_decode_to_the_bin_centre():
    cfg = ModelConfig.paper()
    rng = np.random.default_rng(4)
    d = rng.uniform(0, 2.69, 64)
    th = np.radians(rng.uniform(-5.5, 5.5, 64))
    lo_r, w_r, k_r = bins(cfg, "rotation")
    lo_t, w_t, k_t = bins(cfg, "translation")
    logit = lambda v, lo, w, k: (ordinal_targets(classes_from_values(v, lo, w, k), k) * 2 - 1) * 30  # noqa: E731
    rot, trans = logit(th, lo_r, w_r, k_r), logit(d, lo_t, w_t, k_t)
    for soft in (False, True):
        dth, dd = decode(cfg, rot, trans, soft=soft)
        assert np.abs(dd.numpy() - d).max() <= w_t / 2 + 1e-9
        assert np.abs(dth.numpy() - th).max() <= w_r / 2 + 1e-9
    # Soft decoding is the expectation: logits of 0 everywhere give the middle of the range.
    zero = torch.zeros(1, k_t - 1)
    assert abs(float(decode_soft(zero, lo_t, w_t)) - (lo_t + (0.5 * (k_t - 1) + 0.5) * w_t)) < 1e-9
    assert abs(float(decode_hard(zero, lo_t, w_t)) - (lo_t + 0.5 * w_t)) < 1e-9
