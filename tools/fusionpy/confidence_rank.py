"""How well a run's confidence ranks its wrong frames: what a wrong frame is, the histograms
tools/edge_report.py keeps of the confidence of wrong and right frames, and the AUROC of two such
histograms (summable over runs, so a group of worlds has one pooled figure).
"""
import math

# The confidence histograms of wrong and right frames: bins of [0, 1].
CONFIDENCE_BINS = 50


def is_wrong(f: dict) -> bool:
    """A frame whose motion a user should not have trusted: Δd off by more than 5 cm + 10 % of the
    truth, or Δθ by more than 0.1° + 10 % of the truth."""
    return abs(f["delta_d"] - f["delta_d_gt"]) > 0.05 + 0.1 * abs(f["delta_d_gt"]) or \
        abs(f["delta_theta"] - f["delta_theta_gt"]) > math.radians(0.1) + 0.1 * abs(f["delta_theta_gt"])


def confidence_auroc(wrong: list, right: list):
    """From two histograms over the same confidence bins: the probability that a wrong frame has a
    lower confidence than a right one (ties, frames in the same bin, count half); None without
    frames of both kinds. 1: the confidence puts every wrong frame below every right one; 0.5: chance."""
    nw, nr = sum(wrong), sum(right)
    if nw == 0 or nr == 0:
        return None
    below, total = 0, 0.0   # right frames in the bins below the current one
    for w, r in zip(wrong, right):
        total += w * ((nr - below - r) + 0.5 * r)
        below += r
    return total / (nw * nr)
