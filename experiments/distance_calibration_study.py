#!/usr/bin/env python3
"""Can a fixed map of the network's Δd remove its distance bias? Leave-one-run-out, on `fusion run
--refine none` folders of different worlds: fit on all runs but one, score on that one, for each.

    PYTHONPATH=tools python3 experiments/distance_calibration_study.py RUN [RUN ...]

The map inverts g(true Δd) = E[network Δd | true Δd] (the local mean within ±0.15 m at knots from
0 to 2.7 m, made increasing): a calibrated value is g⁻¹(network Δd), so that a frame of each true
speed reads its speed on average, where the bias is the same in every world. Prints per true-Δd bin
(experiments/distance_bias.py's bins) the mean signed and absolute error of the frames whose
motion came from the network (`origin` network), before and after. Standard library only.
"""
import argparse
import bisect

from distance_bias import BIN_EDGES
from fusionpy import errors, run_files

TOOL = "distance_calibration_study.py"
KNOTS = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.2, 2.4, 2.55, 2.7]
WINDOW_M = 0.15


def network_frames(run: str) -> list:
    path, rows = run_files.frame_rows(TOOL, run)
    out = []
    for n, r in enumerate(rows, start=2):
        try:
            if r["status"] != "held" and r["origin"] == "network":
                out.append((float(r["delta_d_gt"]), float(r["delta_d"])))
        except (KeyError, ValueError):
            errors.fail(TOOL, f"{path}: line {n}: expected status, origin, delta_d and delta_d_gt")
    return out


def fit(frames: list) -> list:
    """g at the knots: the mean network Δd of the frames whose true Δd is within the window."""
    g = []
    for k in KNOTS:
        near = [est for gt, est in frames if abs(gt - k) < WINDOW_M]
        g.append(sum(near) / len(near) if near else k)
    for i in range(1, len(g)):
        g[i] = max(g[i], g[i - 1] + 1e-4)
    return g


def calibrate(g: list, est: float) -> float:
    """g⁻¹(est), linear between knots and shifted beyond them."""
    if est <= g[0]:
        return KNOTS[0] + est - g[0]
    if est >= g[-1]:
        return KNOTS[-1] + est - g[-1]
    i = bisect.bisect(g, est) - 1
    return KNOTS[i] + (KNOTS[i + 1] - KNOTS[i]) * (est - g[i]) / (g[i + 1] - g[i])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="`fusion run --refine none` folders, one world each")
    a = ap.parse_args()
    if len(a.runs) < 2:
        errors.fail(TOOL, f"expected at least two runs (one is left out at a time), found {len(a.runs)}")
    data = {run: network_frames(run) for run in a.runs}
    sums = {i: [0, 0.0, 0.0, 0.0, 0.0] for i in range(len(BIN_EDGES) - 1)}
    for held in a.runs:
        g = fit([f for run, frames in data.items() if run != held for f in frames])
        for gt, est in data[held]:
            cal = calibrate(g, est)
            i = bisect.bisect(BIN_EDGES, gt) - 1
            s = sums[i]
            s[0] += 1
            s[1] += est - gt
            s[2] += cal - gt
            s[3] += abs(est - gt)
            s[4] += abs(cal - gt)
    print("true Δd m    frames   mean error before / after   mean |error| before / after")
    for i, (n, b, c, ab, ac) in sums.items():
        if n:
            hi = BIN_EDGES[i + 1]
            print(f"{BIN_EDGES[i]:.2f}-{hi:.2f}  {n:7d}   {b / n:+.3f} / {c / n:+.3f} m          {ab / n:.3f} / {ac / n:.3f} m")


if __name__ == "__main__":
    main()
