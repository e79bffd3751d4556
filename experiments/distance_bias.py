#!/usr/bin/env python3
"""The distance bias per speed bin: how far the integrated Δd lies from the truth, on average, for
frames of each true speed. An ordinal head trained on a label prior shrinks toward it (slow frames
read long, fast ones short); this measures by how much, for each group of `fusion run` folders.

    PYTHONPATH=tools python3 experiments/distance_bias.py LABEL=RUN[,RUN...] [LABEL=...] [--json OUT]

Reads each RUN/frames.csv (a run over a sequence with ground truth; held frames are skipped) and
bins the frames by their true Δd (`delta_d_gt`). Per bin and group: the frame count, the mean signed
error of the integrated Δd (`delta_d` − truth) and its mean absolute error, in metres, and the mean
signed error relative to the bin's mean true Δd. experiments/spread_calibration.sh runs it on the
validation worlds (docs/results.md "Distance bias"). Standard library only.
"""
import argparse
import os

from fusionpy import errors, json_file, run_files

TOOL = "distance_bias.py"
# Edges of the true-Δd bins, m: stops, crawls, city speeds, finely up to the paper's 2.7 m head, then
# on to the wide heads' 4 m.
BIN_EDGES = [0.0, 0.05, 0.5, 1.0, 1.5, 2.0, 2.4, 2.6, 2.7, 3.0, 3.5, 4.0, float("inf")]


def read_frames(run: str) -> list:
    """(true Δd, integrated Δd) of every estimated frame of RUN/frames.csv."""
    path, rows = run_files.frame_rows(TOOL, run)
    out = []
    for n, r in enumerate(rows, start=2):
        try:
            if r["status"] == "held":
                continue
            out.append((float(r["delta_d_gt"]), float(r["delta_d"])))
        except (KeyError, ValueError):
            errors.fail(TOOL, f"{path}: line {n}: expected status, delta_d and delta_d_gt (a run over a sequence with poses)")
    return out


def bias(frames: list) -> list:
    """One entry per bin: edges, frames, mean signed and absolute error (m), mean true Δd (m)."""
    out = []
    for lo, hi in zip(BIN_EDGES[:-1], BIN_EDGES[1:]):
        inside = [(gt, est) for gt, est in frames if lo <= gt < hi]
        n = len(inside)
        entry = {"lo_m": lo, "hi_m": None if hi == float("inf") else hi, "frames": n}
        if n:
            entry["mean_error_m"] = sum(est - gt for gt, est in inside) / n
            entry["mean_abs_error_m"] = sum(abs(est - gt) for gt, est in inside) / n
            entry["mean_true_m"] = sum(gt for gt, _ in inside) / n
        out.append(entry)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("groups", nargs="+", metavar="LABEL=RUN[,RUN...]", help="a named group of `fusion run` folders")
    ap.add_argument("--json", help="write the report here as JSON")
    a = ap.parse_args()
    report = {"bin_edges_m": [e for e in BIN_EDGES if e != float("inf")], "groups": {}}
    for g in a.groups:
        label, sep, runs = g.partition("=")
        if not sep or not label or not runs:
            errors.fail(TOOL, f"argument '{g}': expected LABEL=RUN[,RUN...]")
        frames = [f for run in runs.split(",") for f in read_frames(run)]
        report["groups"][label] = {"runs": [os.path.basename(os.path.normpath(r)) for r in runs.split(",")],
                                   "bins": bias(frames)}
        print(label)
        for b in report["groups"][label]["bins"]:
            if b["frames"]:
                hi = "inf" if b["hi_m"] is None else f"{b['hi_m']:.2f}"
                print(f"  true Δd {b['lo_m']:.2f}-{hi} m: {b['frames']:5d} frames, mean error {b['mean_error_m']:+.4f} m, "
                      f"mean |error| {b['mean_abs_error_m']:.4f} m")
    if a.json:
        json_file.save(TOOL, a.json, report)


if __name__ == "__main__":
    main()
