#!/usr/bin/env python3
"""Decoding study: how much of a trained model's drift is its decoding, not its features.

Runs a checkpoint over the consecutive pairs of some caches (validation or diagnosis worlds, never
the test), decodes the ordinal logits several ways, integrates each (docs/spec.md §7), and scores each
trajectory with `fusion eval` against the cache's own ground truth (the same metric as the tables):

  soft          E[y] = Σ σ(logit_k) (the engine's decoding)
  flat-prior    the pmf p(y = k) = σ(l_{k-1}) − σ(l_k) divided by the training pairs' label
                histogram (smoothed), renormalised, then its mean: the ordinal head's posterior
                with the label prior it learned taken out again (an uncertain model falls back
                toward its training prior: slow frames read long, fast frames short)
  flat-d        flat-prior for Δd, soft for Δθ
  mirror        the mean of the pair and its mirror image (scans reversed in azimuth, images
                flipped left-right; Δθ negated back): a left-right asymmetry cancels
  both          mirror, then flat-prior

The engine ships flat-d (fusion::Decoding::flat_prior, the prior from
export_weights.py --translation-prior: fusionpy/label_prior.py, the same code as here).

    PYTHONPATH=tools /usr/bin/python3 experiments/decoding_study.py CHECKPOINT --caches C [C ...] --prior-caches C [C ...]
        [--strides 1 2] [--uniform-mix 0.02] [--no-mirror] [--fusion build/tools/fusion] [--out FILE.json]
        [--threads 2]

e.g. (docs/results.md) the shipped laser on the validation and gap worlds, with RUNS_DIR the
folder of tools/train_shipped.sh and DATA_ROOT that of tools/make_kitti_split.sh:
    PYTHONPATH=tools /usr/bin/python3 experiments/decoding_study.py RUNS_DIR/laser_worlds_bn/best.pt \
        --caches DATA_ROOT/cache/{val-04,val-06,val-drive,gap-00,gap-05} \
        --prior-caches DATA_ROOT/cache/{laser,mirrored-laser,turns-laser,worlds}-*
"""
import argparse
import json
import math
import os
import subprocess
import tempfile

import numpy as np
import torch

from fusionpy import errors, label_prior
from fusionpy.model import bins, load_checkpoint
from fusionpy.training_data import PairSet, images_to_chw, open_caches, planar_motions

TOOL = "decoding_study.py"


def prior_of(caches, strides, cfg, head: str, uniform_mix: float) -> np.ndarray:
    """The training label prior of `head` (fusionpy.label_prior), as probabilities [K]."""
    lo, width, k = bins(cfg, head)
    return np.exp(label_prior.log_prior(label_prior.label_histogram(caches, strides, lo, width, k, head), uniform_mix))


def decode_soft(logits, lo, width):
    return lo + (1.0 / (1.0 + np.exp(-logits.astype(np.float64)))).sum(axis=1) * width + 0.5 * width


def decode_flat(logits, prior, lo, width):
    return label_prior.decode_flat_prior(logits, np.log(prior), lo, width)


def run_model(model, cache, need_scans, need_images, mirror: bool, batch: int = 64):
    """Logits (rotation [N-1, Kr-1], translation [N-1, Kt-1]) of the consecutive pairs."""
    ps = PairSet([cache], need_scans, need_images)
    ps.rotation_bins = bins(model.cfg, "rotation")   # what PairSet.augment sets; mirroring needs it
    rot, tra = [], []
    with torch.no_grad():
        for s in range(0, len(ps), batch):
            pos = np.arange(s, min(s + batch, len(ps)))
            b = ps.batch(pos, np.full(len(pos), mirror) if mirror else None)
            scans = torch.from_numpy(b["scans"]) if need_scans else None
            images = images_to_chw(b["images"], "cpu") if need_images else None
            r, t = model(scans, images)
            rot.append(r.numpy())
            tra.append(t.numpy())
    return np.concatenate(rot), np.concatenate(tra)


def integrate(delta_d, delta_theta) -> np.ndarray:
    """docs/spec.md §7 (chord integration) -> KITTI rows [N, 12]."""
    x = z = th = 0.0
    rows = [(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)]
    for d, dt in zip(delta_d, delta_theta):
        x += d * math.sin(th + dt / 2)
        z += d * math.cos(th + dt / 2)
        th += dt
        c, s = math.cos(th), math.sin(th)
        rows.append((c, 0.0, s, x, 0.0, 1.0, 0.0, 0.0, -s, 0.0, c, z))
    return np.array(rows)


def kitti_eval(fusion, gt_rows, est_rows, work):
    gt, est = os.path.join(work, "gt.txt"), os.path.join(work, "est.txt")
    np.savetxt(gt, gt_rows, fmt="%.9e")
    np.savetxt(est, est_rows, fmt="%.9e")
    out = subprocess.run([fusion, "eval", "--json", gt, est], capture_output=True, text=True)
    if out.returncode != 0:
        errors.fail(TOOL, f"{fusion} eval: {out.stderr.strip()}")
    return json.loads(out.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--caches", nargs="+", required=True)
    ap.add_argument("--prior-caches", nargs="+", required=True, help="the model's training caches")
    ap.add_argument("--strides", type=int, nargs="+", default=[1, 2], help="its training strides")
    ap.add_argument("--uniform-mix", type=float, default=label_prior.UNIFORM_MIX,
                    help="prior = (1 - m) histogram + m uniform (default: the exporter's)")
    ap.add_argument("--fusion", default="build/tools/fusion")
    ap.add_argument("--no-mirror", action="store_true", help="skip the mirror variants (half the forward passes)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default=None, help="write the per-variant results to this JSON file")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    model = load_checkpoint(a.checkpoint).eval()
    cfg, kind = model.cfg, model.kind
    need_scans, need_images = kind in ("fusion", "laser"), kind in ("fusion", "camera")
    try:
        priors = open_caches(a.prior_caches, False, False, cfg)
        prior = {h: prior_of(priors, a.strides, cfg, h, a.uniform_mix) for h in ("rotation", "translation")}
        caches = open_caches(a.caches, need_scans, need_images, cfg)
    except ValueError as e:                      # training_data.CacheError, a bad stride or mix
        errors.fail(TOOL, str(e))
    lo_r, w_r, _ = bins(cfg, "rotation")
    lo_t, w_t, _ = bins(cfg, "translation")
    results = {}
    with tempfile.TemporaryDirectory() as work:
        for cache in caches:
            r0, t0 = run_model(model, cache, need_scans, need_images, False)
            r1, t1 = (None, None) if a.no_mirror else run_model(model, cache, need_scans, need_images, True)
            true_d, true_th = planar_motions(cache.poses, np.arange(cache.frames - 1), 1)
            gt = np.array([np.concatenate([p[0], p[1], p[2]]) for p in cache.poses])
            variants = {
                "oracle": (true_d, true_th),
                "soft": (decode_soft(t0, lo_t, w_t), decode_soft(r0, lo_r, w_r)),
                "flat-prior": (decode_flat(t0, prior["translation"], lo_t, w_t),
                               decode_flat(r0, prior["rotation"], lo_r, w_r)),
                "flat-d": (decode_flat(t0, prior["translation"], lo_t, w_t), decode_soft(r0, lo_r, w_r)),
            }
            if not a.no_mirror:
                variants["mirror"] = ((decode_soft(t0, lo_t, w_t) + decode_soft(t1, lo_t, w_t)) / 2,
                                      (decode_soft(r0, lo_r, w_r) - decode_soft(r1, lo_r, w_r)) / 2)
                variants["both"] = ((decode_flat(t0, prior["translation"], lo_t, w_t) +
                                     decode_flat(t1, prior["translation"], lo_t, w_t)) / 2,
                                    (decode_flat(r0, prior["rotation"], lo_r, w_r) -
                                     decode_flat(r1, prior["rotation"], lo_r, w_r)) / 2)
            for name, (d, th) in variants.items():
                m = kitti_eval(a.fusion, gt, integrate(d, th), work)
                slow = (true_d >= 0.05) & (true_d < 0.5)
                off = m["pooled"]["official"]
                row = {"t_rel": off["t_rel_percent"], "r_rel": off["r_rel_deg_per_100m"],
                       "sigma_t": float(np.mean(np.abs(d - true_d))),
                       "sigma_r": float(np.degrees(np.mean(np.abs(th - true_th)))),
                       "heading_bias_mdeg": float(1000 * np.degrees(np.mean(th - true_th))),
                       "distance_scale": float(d.sum() / true_d.sum()),
                       "slow_bias_mm": float(1000 * np.mean((d - true_d)[slow])) if slow.any() else float("nan")}
                results.setdefault(cache.name, {})[name] = row
                print(f"{cache.name:14s} {name:10s} t_rel {row['t_rel']:6.2f} %  r_rel {row['r_rel']:5.2f}  "
                      f"σ_t {row['sigma_t']:.4f} m  σ_r {row['sigma_r']:.4f}°  heading bias {row['heading_bias_mdeg']:+6.1f} m°  "
                      f"scale {row['distance_scale']:.4f}  slow {row['slow_bias_mm']:+6.1f} mm", flush=True)
    if a.out:
        with open(a.out, "w") as fh:
            json.dump(results, fh, indent=1)


if __name__ == "__main__":
    main()
