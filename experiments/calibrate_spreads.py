"""Fit the Odometer's spread calibration (OdometerConfig::spread_calibration) on validation runs.

    PYTHONPATH=tools python3 experiments/calibrate_spreads.py RUN_DIR [RUN_DIR ...] [--json OUT]
    PYTHONPATH=tools python3 experiments/calibrate_spreads.py RUN_DIR [RUN_DIR ...] --check FIT_JSON [--json OUT]
    ... [--widened RUNS_FIT_JSON]   (either form: the spreads as reported, widening included)

Each RUN_DIR is a `fusion run` over a validation world with ground truth (with and without
--refine none, so that both origins have frames). For each origin (network, icp) and coordinate
(Δd, Δθ) the predicted standard deviation is sigma = hypot(a * s, b * Δd), s the head's ordinal
spread in its unit (frames.csv translation_ordinal_spread_m, rotation_ordinal_spread_rad) and Δd
the distance integrated. For each b of a grid, a is the smallest factor with which +-2 sigma covers
95 % of all the frames; the b kept is the one whose worst world is best covered (errors grow with
speed, which the spread alone misses on the highway worlds), the smaller mean sigma among equals.
A b that covers 95 % on its own (a = 0) is no candidate: sigma would be 0 for a standing car, which
the Odometer refuses (it needs a > 0).
Frames that are held or motion_out_of_range are left out (their deviation is a fixed share of the
motion). With --widened RUNS_FIT_JSON (the fit the runs were made with, the C++ defaults of their
build), the fit is of the spread the Odometer reports rather than of the calibrated one alone: each
frame's reported spread (frames.csv translation_spread_m, rotation_spread_rad) above
hypot(a * s, b * Δd) with RUNS_FIT_JSON's factors is the Odometer's widening (toward a contested
ICP motion, the cross-check's heading, the terrain check's motion) and stays a floor, so a frame
covers when its error is within 2 max(hypot(a * s, b * Δd), floor). Prints the fit, each world's
coverage, and the C++ defaults. With --check, nothing is fitted: the coverage of FIT_JSON's
factors (an earlier --json) on these runs, pooled and per world, is printed (and written with
--json, in the fit's own form): how a fit holds on worlds it never saw; runs named SEQ-wN of the
city (07, 10) and highway (01, 01-fast) are also pooled per configuration (the run's folder) and
group, as the held-out criteria pool them ("groups").
Standard library only.
"""
import argparse
import math
import os
import re

from fusionpy import errors, json_file, run_files
from fusionpy.held_out import GROUPS

GRIDS = {"d": [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06], "theta": [0.0, 0.0001, 0.0002, 0.0003, 0.0004, 0.0005, 0.0006]}
COLUMNS = {"d": ("delta_d", "delta_d_gt", "translation_ordinal_spread_m"),
           "theta": ("delta_theta", "delta_theta_gt", "rotation_ordinal_spread_rad")}
REPORTED = {"d": "translation_spread_m", "theta": "rotation_spread_rad"}
FIT_KEYS = {"network": {"d": "network_d", "theta": "network_theta"}, "icp": {"d": "icp_d", "theta": "icp_theta"}}


def fail(msg: str) -> None:
    errors.fail("calibrate_spreads", msg)


def factors(path: str, origins) -> dict:
    """origin -> coordinate -> (a, b) of a fit file (an earlier --json), for each of `origins`."""
    fit = json_file.load("calibrate_spreads", path, "a spread fit (calibrate_spreads.py --json)")
    out = {}
    for origin in origins:
        for coord, key in FIT_KEYS[origin].items():
            entry = fit.get(key)
            if not isinstance(entry, dict) or not all(isinstance(entry.get(k), (int, float)) for k in ("a", "b")):
                fail(f"{path}: {key}: expected an object with numbers a and b, found {entry!r}")
            out.setdefault(origin, {})[coord] = (float(entry["a"]), float(entry["b"]))
    return out


def widening_floor(reported: float, spread: float, distance: float, ab) -> float:
    """The part of a reported spread that the calibration does not explain: the reported spread where
    it exceeds hypot(a * s, b * distance) beyond the csv's rounding, else 0."""
    base = math.hypot(ab[0] * spread, ab[1] * distance)
    return reported if reported > base * 1.001 + 2e-6 else 0.0


def read(run_dirs: list, widened_fit=None) -> dict:
    """origin -> list of (world, coordinate -> (error, spread, floor), distance). `widened_fit`: the
    fit file the runs were made with, to recover each frame's widening floor; None: floors of 0."""
    out = {}
    for run in run_dirs:
        path, rows = run_files.frame_rows("calibrate_spreads", run)
        for n, r in enumerate(rows, start=2):
            if r.get("status") == "held" or "motion_out_of_range" in r.get("faults", "").split("|"):
                continue
            if r.get("origin") not in ("network", "icp"):
                continue
            try:
                frame = {c: (abs(float(r[v]) - float(r[g])), float(r[s]), float(r[REPORTED[c]]) if widened_fit else 0.0)
                         for c, (v, g, s) in COLUMNS.items()}
                out.setdefault(r["origin"], []).append((run, frame, abs(float(r["delta_d"]))))
            except (KeyError, ValueError):
                fail(f"{path}: line {n}: expected the ground truth and the ordinal spreads of a `fusion run` "
                     f"(columns {', '.join(sum((list(c) for c in COLUMNS.values()), []))}"
                     f"{', ' + ', '.join(REPORTED.values()) if widened_fit else ''})")
    if not out:
        fail("no estimated frame of origin network or icp in the runs given")
    if widened_fit:   # the reported spreads read above become the floors they imply
        fit = factors(widened_fit, out)
        for origin, rows in out.items():
            for i, (w, frame, d) in enumerate(rows):
                rows[i] = (w, {c: (e, s, widening_floor(rep, s, d, fit[origin][c])) for c, (e, s, rep) in frame.items()}, d)
    return out


def sigma(f, coord, a, b, d) -> float:
    """The spread the Odometer reports with factors a, b: the calibrated one, at least the widening."""
    return max(math.hypot(a * f[coord][1], b * d), f[coord][2])


def coverage(rows, coord, a, b) -> float:
    return sum(f[coord][0] <= 2 * sigma(f, coord, a, b, d) for _, f, d in rows) / len(rows)


def smallest_factor(rows, coord, b) -> float:
    lo, hi = 0.0, 100.0
    if coverage(rows, coord, hi, b) < 0.95:
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if coverage(rows, coord, mid, b) >= 0.95 else (mid, hi)
    return hi


def describe(rows, coord, a, b) -> dict:
    names = short_names({r[0] for r in rows})
    worlds = {names[w]: coverage([r for r in rows if r[0] == w], coord, a, b) for w in sorted({r[0] for r in rows})}
    return {"a": a, "b": b, "frames": len(rows), "pooled_coverage": coverage(rows, coord, a, b),
            "mean_sigma": sum(sigma(f, coord, a, b, d) for _, f, d in rows) / len(rows),
            "coverage_by_world": worlds}


def short_names(runs) -> dict:
    """Each run folder's name: its last path component, or as many of the last ones as make the names
    unique (fusion/01-w0 beside fusion_unrefined/01-w0); never the caller's absolute path."""
    parts = {w: os.path.normpath(w).split(os.sep) for w in runs}
    for k in range(1, max((len(p) for p in parts.values()), default=1) + 1):
        names = {w: "/".join(p[-k:]) for w, p in parts.items()}
        if len(set(names.values())) == len(names):
            return names
    return {w: os.path.normpath(w) for w in runs}


def show(origin: str, coord: str, f: dict) -> None:
    print(f"{origin:8} {coord:5} a {f['a']:.3f} b {f['b']:g}: pooled {100 * f['pooled_coverage']:.1f} % of "
          f"{f['frames']} frames; by world " +
          ", ".join(f"{w} {100 * c:.0f} %" for w, c in f["coverage_by_world"].items()))


def check(data: dict, fit_path: str) -> dict:
    """The coverage of an earlier fit's factors on these runs."""
    fit = factors(fit_path, data)
    out = {}
    for origin, rows in sorted(data.items()):
        for coord in ("d", "theta"):
            key = f"{origin}_{coord}"
            out[key] = describe(rows, coord, *fit[origin][coord])
            show(origin, coord, out[key])
    # Every estimated frame of a run, whatever its origin, each with its origin's factors: what a
    # user of that configuration sees (a refined run mixes network and icp frames).
    for coord in ("d", "theta"):
        hits, frames = {}, {}
        for origin, rows in data.items():
            e = out[f"{origin}_{coord}"]
            for w, f, d in rows:
                hits[w] = hits.get(w, 0) + (f[coord][0] <= 2 * sigma(f, coord, e["a"], e["b"], d))
                frames[w] = frames.get(w, 0) + 1
        names = short_names(frames)
        out[f"all_{coord}"] = {"frames": sum(frames.values()), "pooled_coverage": sum(hits.values()) / sum(frames.values()),
                               "coverage_by_world": {names[w]: hits[w] / frames[w] for w in sorted(frames)}}
        print(f"all      {coord:5} every origin: pooled {100 * out[f'all_{coord}']['pooled_coverage']:.1f} %; by world " +
              ", ".join(f"{w} {100 * c:.1f} %" for w, c in out[f"all_{coord}"]["coverage_by_world"].items()))
        # Pooled as the held-out criteria pool (experiments/holdout_criteria.py): per configuration
        # (the run's folder, fusion/ or fusion_unrefined/) over the city's and the highway's runs.
        for w in sorted(frames):
            sequence = re.sub(r"-w[0-9]+$", "", os.path.basename(os.path.normpath(w)))
            group = next((g for g, seqs in GROUPS.items() if sequence in seqs), None)
            if group is None:
                continue
            key = f"{os.path.basename(os.path.dirname(os.path.normpath(w)))} {group}"
            g = out.setdefault("groups", {}).setdefault(key, {}).setdefault(coord, {"frames": 0, "covered": 0})
            g["frames"] += frames[w]
            g["covered"] += hits[w]
    for key, g in sorted(out.get("groups", {}).items()):
        print(f"{key}: " + ", ".join(f"{c} {100 * v['covered'] / v['frames']:.1f} % of {v['frames']}" for c, v in g.items()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="`fusion run` folders over validation worlds")
    ap.add_argument("--json", help="write the fit (or, with --check, the coverage) here")
    ap.add_argument("--check", metavar="FIT_JSON", help="fit nothing: the coverage of this fit on the runs")
    ap.add_argument("--widened", metavar="RUNS_FIT_JSON",
                    help="the fit the runs were made with: cover the spreads as reported, widening included")
    a = ap.parse_args()
    data = read(a.runs, a.widened)
    if a.check:
        out = check(data, a.check)
        if a.json:
            json_file.save("calibrate_spreads", a.json, out)
        return
    fit = {}
    for origin, rows in sorted(data.items()):
        for coord in ("d", "theta"):
            best = None
            for b in GRIDS[coord]:
                k = smallest_factor(rows, coord, b)
                if k <= 0.0 or coverage(rows, coord, 0.0, b) >= 0.95:
                    continue                     # b alone covers: a = 0, sigma 0 at a standstill
                candidate = describe(rows, coord, k, b)
                key = (round(min(candidate["coverage_by_world"].values()), 3), -candidate["mean_sigma"])
                if best is None or key > best[0]:
                    best = (key, candidate)
            if best is None:
                fail(f"{origin} {coord}: every b of the grid covers 95 % of the frames alone; expected one that "
                     "needs a > 0 (extend the grid downwards)")
            fit[f"{origin}_{coord}"] = best[1]
            show(origin, coord, best[1])
    names = {"network_d": "network_translation", "network_theta": "network_rotation",
             "icp_d": "icp_translation", "icp_theta": "icp_rotation"}
    print("C++ defaults (SpreadCalibration):")
    for k, n in names.items():
        if k in fit:
            print(f"  {n} = {fit[k]['a']:.3f}, {n}_per_m = {fit[k]['b']:g}")
    if a.json:
        json_file.save("calibrate_spreads", a.json, fit)


if __name__ == "__main__":
    main()
