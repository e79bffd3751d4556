"""The translation-label prior of a model's training pairs, for flat-prior decoding (weight format
version 3: head_translation.log_prior, docs/weight-format.md; the engine's ordinal.hpp).

An ordinal head trained on pairs whose Δd follow a histogram prior_k learns (roughly) the posterior
p(k | input) ∝ likelihood · prior_k: an unsure head falls back toward the training labels' mean.
Flat-prior decoding divides prior_k out again. The prior is the histogram of the training pairs' class
at every training stride (the pairs train.py --augment draws), add-one smoothed, then mixed with the
uniform distribution (`uniform_mix`: a floor, so that a class the training hardly saw cannot take
over an unsure frame).

The top class is not a bin: docs/spec.md §6's clamp puts every Δd ≥ lo + (K - 1) width in it, so its count
is the whole tail (the stride-2 pairs at highway speed: 19 % of the fusion heads' training pairs,
50 times its neighbour's count). Dividing that out would read every fast frame short; the prior
gives the top class the count of the class below it instead (`censored_top`).
"""
from typing import Sequence

import numpy as np

from .ordinal import classes_from_values
from .training_data import planar_motions

UNIFORM_MIX = 0.02   # the shipped files' floor (experiments/decoding_study.py: 0, 0.02 and 0.1 within 0.03 pp)


def label_histogram(caches, strides: Sequence[int], lo: float, width: float, classes: int, head: str) -> np.ndarray:
    """Counts [classes] of the pairs (i, i + s) of every cache and stride s, by `head`
    ("translation": Δd, "rotation": Δθ)."""
    counts = np.zeros(classes, np.float64)
    for c in caches:
        if c.poses is None:
            raise ValueError(f"{c.path}: arrays.poses: expected present for the label prior, found missing")
        for s in strides:
            if not 1 <= s < c.frames:
                raise ValueError(f"{c.path}: stride {s}: expected 1 <= stride < frames ({c.frames})")
            d, th = planar_motions(c.poses, np.arange(c.frames - s, dtype=np.int64), s)
            counts += np.bincount(classes_from_values(d if head == "translation" else th, lo, width, classes),
                                  minlength=classes)
    return counts


def log_prior(counts: np.ndarray, uniform_mix: float = UNIFORM_MIX, censored_top: bool = True) -> np.ndarray:
    """log((1 - m) (c + 1) / sum + m / K), float64 [K], with c = counts and, when censored_top, the
    top class's count replaced by the count of the class below it (the top class holds the tail)."""
    if not 0.0 <= uniform_mix <= 1.0:
        raise ValueError(f"uniform_mix: expected 0..1, found {uniform_mix}")
    counts = np.asarray(counts, np.float64).copy()
    if censored_top and len(counts) >= 2:
        counts[-1] = counts[-2]
    smoothed = (counts + 1.0) / (counts + 1.0).sum()
    return np.log((1.0 - uniform_mix) * smoothed + uniform_mix / len(counts))


def decode_flat_prior(logits: np.ndarray, log_prior_k: np.ndarray, lo: float, width: float) -> np.ndarray:
    """[B, K-1] ordinal logits -> [B] values: the class distribution p_k = P(y > k-1) - P(y > k)
    (clipped at 0) over exp(log_prior_k), renormalised, its mean at the bin centres."""
    s = 1.0 / (1.0 + np.exp(-logits.astype(np.float64)))
    ones, zeros = np.ones((len(s), 1)), np.zeros((len(s), 1))
    p = np.clip(np.concatenate([ones, s], axis=1) - np.concatenate([s, zeros], axis=1), 0.0, None)
    w = p * np.exp(-log_prior_k)
    return lo + (w @ np.arange(w.shape[1]) / w.sum(axis=1) + 0.5) * width


def training_record(checkpoint: str, depth: int = 0):
    """(caches, strides) a checkpoint of tools/train.py trained on (its "run" record: train, strides
    and augment); for a checkpoint of tools/recalibrate_batchnorm.py, those of the checkpoint it
    came from. ValueError naming the file when the record is missing."""
    from . import safe_checkpoint
    ckpt = safe_checkpoint.load(checkpoint)
    run = ckpt.get("run")
    if isinstance(run, dict) and isinstance(run.get("train"), list) and run["train"]:
        strides = [int(s) for s in run.get("strides") or [1]] if run.get("augment") else [1]
        return [str(p) for p in run["train"]], strides
    source = (ckpt.get("batchnorm_recalibration") or {}).get("from")
    if isinstance(source, str) and depth < 8:
        return training_record(source, depth + 1)
    raise ValueError(f"{checkpoint}: run.train: expected the training caches tools/train.py records "
                     f"(or batchnorm_recalibration.from), found neither; name the caches after --translation-prior")
