"""tools/extend_heads.py: the extended network reads every pair exactly as the file's thresholds do,
learns only the new thresholds beyond the edges (leaving out pairs far beyond them), carries the
file's translation prior to the wide classes, resumes from its run folder, and refuses a run folder
started with other options; tools/paper_heads.py gives the extended file's paper-head file back.
Run: /usr/bin/python3 -m pytest tests/python
"""
import dataclasses
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

import train
import train_caches
from fusionpy import safe_checkpoint
from fusionpy.model import FusionV1, load_checkpoint, save_checkpoint
from make_random_checkpoint import randomize

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")


def run(tool, *args):
    return subprocess.run([sys.executable, os.path.join(TOOLS, tool), *map(str, args)],
                          capture_output=True, text=True)


@pytest.fixture(params=["laser", "fusion"])
def shipped(request, tmp_path):
    """A random tiny-channels file with the paper heads and a translation prior, and two caches
    (pairs up to 2.7 m a frame: the stride-2 pairs reach beyond the edge)."""
    train_caches.write_cache(str(tmp_path / "c00"), "00", 33, 1)
    train_caches.write_cache(str(tmp_path / "c07"), "07", 9, 2)
    cfg = dataclasses.replace(train.tiny_channels_config(), laser_batchnorm=False, laser_difference_gain=0.0)
    model = FusionV1(cfg, request.param)
    randomize(model, 3)
    save_checkpoint(model, str(tmp_path / "m.pt"))
    r = run("export_weights.py", tmp_path / "m.pt", tmp_path / "m.fwt", "--dtype", "f32",
            "--translation-prior", tmp_path / "c00")
    assert r.returncode == 0, r.stderr
    return tmp_path


def extend(tmp, out, *extra):
    return run("extend_heads.py", tmp / "m.fwt", out, "--train", tmp / "c00", "--val", tmp / "c07",
               "--config", "tiny-channels", "--hidden", "8", "--epochs", "2", "--max-pairs", "0",
               "--threads", "1", *extra)


def head_logits(model, f):
    with torch.no_grad():
        return [getattr(model, f"head_{h}")(f).double().numpy() for h in ("rotation", "translation")]


def test_the_extended_heads_keep_the_files_thresholds_and_learn_the_new_ones(shipped):
    r = extend(shipped, shipped / "run")
    assert r.returncode == 0, r.stderr
    # Stride-2 pairs of up to 5.4 m: those above 4.4 m (the tail margin) are left out.
    left_out = [line for line in r.stdout.splitlines() if "train:" in line and "tail margin" in line]
    assert left_out and int(left_out[0].split("train: ")[1].split()[0]) > 0, r.stdout
    blob = safe_checkpoint.load(str(shipped / "run" / "extended.pt"))
    wide = load_checkpoint(str(shipped / "run" / "extended.pt")).eval()
    paper = load_checkpoint(str(shipped / "m.pt")).eval()
    for k, v in train.head_bins("wide").items():
        assert getattr(wide.cfg, k) == pytest.approx(v), k
    assert wide.cfg.head_hidden == paper.cfg.head_hidden + 8
    f = torch.randn(16, paper.cfg.head_inputs(paper.kind)) * 3
    (wr, wt), (pr, pt) = head_logits(wide, f), head_logits(paper, f)
    assert np.abs(wt[:, :269] - pt).max() < 1e-4                  # translation: thresholds 0..268 kept
    assert np.abs(wr[:, 44:155] - pr).max() < 1e-4                 # rotation: 44 new ones below, 44 above
    # The new thresholds moved from their starting logits (±8, bias only) during training.
    assert np.abs(wt[:, 269:] + 8).max() > 1e-3 and np.abs(wr[:, :44] - 8).max() > 1e-3
    lp = np.asarray(blob["translation_log_prior"])
    assert lp.shape == (400,) and np.isclose(np.exp(lp).sum(), 1.0)
    assert np.allclose(lp[270:], lp[269])                          # the top class's value carried on
    r = run("export_weights.py", shipped / "run" / "extended.pt", shipped / "wide.fwt", "--dtype", "f32",
            "--translation-prior")
    assert r.returncode == 0, r.stderr
    assert "translation_log_prior" in r.stdout
    r = run("check_weight_file.py", shipped / "wide.fwt")
    assert r.returncode == 0, r.stdout + r.stderr


def test_a_run_resumes_and_refuses_other_options(shipped):
    assert extend(shipped, shipped / "run").returncode == 0
    first = torch.load(str(shipped / "run" / "extended.pt"))["state_dict"]
    r = extend(shipped, shipped / "run")
    assert r.returncode == 0, r.stderr
    assert "resumed after epoch 2" in r.stdout
    again = torch.load(str(shipped / "run" / "extended.pt"))["state_dict"]
    assert all(torch.equal(first[k], again[k]) for k in first)
    r = extend(shipped, shipped / "run", "--lr", "1e-2")
    assert r.returncode == 1
    assert "options.json" in r.stderr and "lr" in r.stderr


def test_a_file_with_wide_heads_has_nothing_to_extend(shipped):
    r = run("import_weights.py", shipped / "m.fwt", shipped / "w.pt", "--config", "tiny-channels", "--heads", "wide")
    assert r.returncode == 0, r.stderr
    r = run("export_weights.py", shipped / "w.pt", shipped / "w.fwt", "--dtype", "f32")
    assert r.returncode == 0, r.stderr
    r = run("extend_heads.py", shipped / "w.fwt", shipped / "run", "--train", shipped / "c00", "--val",
            shipped / "c07", "--config", "tiny-channels")
    assert r.returncode == 1
    assert "nothing to extend" in r.stderr


def test_paper_heads_gives_back_the_file_that_was_extended(shipped):
    import check_weight_file as cwf
    assert extend(shipped, shipped / "run").returncode == 0
    r = run("export_weights.py", shipped / "run" / "extended.pt", shipped / "wide.fwt", "--dtype", "f32",
            "--translation-prior")
    assert r.returncode == 0, r.stderr
    r = run("paper_heads.py", shipped / "wide.fwt", shipped / "back.fwt")
    assert r.returncode == 0, r.stderr
    assert "paper heads" in r.stdout

    def read(path):
        data = open(path, "rb").read()
        ck = cwf.Checker(str(path))
        h = cwf.parse_header(ck, data)
        return h, cwf.parse_table(ck, data, h), ck
    (h0, t0, _), (h1, t1, ck) = read(shipped / "m.fwt"), read(shipped / "back.fwt")
    assert not ck.errors, ck.errors
    for k in ("head_hidden", "rotation_classes", "rotation_lo", "rotation_width", "translation_classes",
              "translation_lo", "translation_width", "translation_prior", "model_kind"):
        assert h1[k] == h0[k], k
    assert set(t1) == set(t0)
    for name in t0:
        if name == "head_translation.log_prior":
            assert np.abs(t1[name] - t0[name]).max() < 1e-6, name
        else:
            assert np.array_equal(t1[name], t0[name]), name   # every weight exactly the file's
    assert run("check_weight_file.py", shipped / "back.fwt").returncode == 0
    # A file that is no extension (the paper file itself, or its heads read by every unit) is refused.
    r = run("paper_heads.py", shipped / "m.fwt", shipped / "again.fwt")
    assert r.returncode == 1 and "rotation_classes" in r.stderr and "an extended file" in r.stderr, r.stderr
    r = run("import_weights.py", shipped / "m.fwt", shipped / "w.pt", "--config", "tiny-channels", "--heads", "wide")
    assert r.returncode == 0, r.stderr
    assert run("export_weights.py", shipped / "w.pt", shipped / "w.fwt", "--dtype", "f32").returncode == 0
    r = run("paper_heads.py", shipped / "w.fwt", shipped / "again.fwt")
    assert r.returncode == 1 and "fc2.weight" in r.stderr and "all" in r.stderr, r.stderr
