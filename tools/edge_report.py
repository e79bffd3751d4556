"""How a `fusion run` treats the frames at and beyond the edges of its heads' range.

    python3 tools/edge_report.py RUN_DIR [RUN_DIR ...] [--translation-top 4.0] [--rotation-edge-deg 10] [--json OUT]
    python3 tools/edge_report.py --markdown REPORT.json    # its table (as docs/results.md shows it)

Reads each RUN_DIR/frames.csv (a run over a sequence with ground truth) and sorts its frames by the
true motion: beyond the heads' range (true Δd above --translation-top, or |Δθ| above
--rotation-edge-deg: the shipped files' bins unless given) or inside it. For the frames beyond, the
share that is flagged motion_out_of_range or integrated within 10 % of the truth (per coordinate
beyond the edge: Δd for a fast frame, Δθ for a sharp turn); for the frames inside, the share
flagged. Then the integrated motion's error by origin (network, icp, constant_velocity) on the
flagged frames, and the run's t_rel (its summary.json). Then the frames of a standing car (true Δd
below STANDING_M a frame): how many, the distance the run integrated over them (the truth's is
at most STANDING_M each), and the mean confidence of the estimated ones beside that of the
estimated frames in motion. Then how the confidence ranks the wrong frames (is_wrong: Δd off by more
than 5 cm + 10 % of the truth, or Δθ by more than 0.1° + 10 %): the estimated frames' confidences
in CONFIDENCE_BINS bins, wrong and right apart (sums over runs give a pooled AUROC,
confidence_auroc). --markdown turns a --json report into one table row per run. Standard library only (the python3 first on PATH has no numpy).
"""
import argparse
import math
import os
import sys

from fusionpy import doc_tables, errors, json_file, run_files
from fusionpy.confidence_rank import CONFIDENCE_BINS, confidence_auroc, is_wrong


# A frame whose true Δd is below this (m) is a standing car's: 0.72 km/h at 10 Hz.
STANDING_M = 0.02
def fail(msg: str) -> None:
    errors.fail("edge_report", msg)


def read_frames(run_dir: str) -> list:
    path, rows = run_files.frame_rows("edge_report", run_dir)
    needed = ("delta_d", "delta_theta", "delta_d_gt", "delta_theta_gt", "faults", "status")  # origin is optional
    if rows and any(k not in rows[0] for k in needed):
        fail(f"{path}: expected the columns {', '.join(needed)} of `fusion run`, found {', '.join(rows[0])}")
    frames = []
    for n, r in enumerate(rows, start=2):
        if r["delta_d_gt"] == "":
            fail(f"{path}: line {n}: delta_d_gt: expected the ground truth (a sequence with poses), found it empty")
        try:
            frames.append({k: float(r[k]) for k in ("delta_d", "delta_theta", "delta_d_gt", "delta_theta_gt")}
                          | {k: float(r.get(k) or "nan") for k in ("translation_spread_m", "rotation_spread_rad", "confidence")}
                          | {"faults": r["faults"], "status": r["status"], "origin": r.get("origin") or "unknown"})
        except ValueError:
            fail(f"{path}: line {n}: expected numbers in delta_d, delta_theta, delta_d_gt, delta_theta_gt")
    return frames


def report(frames: list, translation_top: float, rotation_edge: float) -> dict:
    beyond = {"frames": 0, "flagged": 0, "within_10_percent": 0, "flagged_or_within": 0}
    inside = {"frames": 0, "flagged": 0}
    by_origin = {}
    standing = {"frames": 0, "integrated_m": 0.0, "true_m": 0.0}
    # Mean confidence of the estimated (not held) frames, standing and moving: [sum, count].
    confidence = {"standing": [0.0, 0], "moving": [0.0, 0]}
    ranked = {"bins": CONFIDENCE_BINS, "wrong": [0] * CONFIDENCE_BINS, "right": [0] * CONFIDENCE_BINS}
    # The spreads as standard deviations: the share of the estimated, unflagged frames whose error
    # lies within two spreads (what a well-calibrated spread gives for ~95 %).
    covered = {"frames": 0, "delta_d_within_2_spreads": 0, "delta_theta_within_2_spreads": 0}
    for f in frames:
        if f["status"] not in ("held", "icp") and "motion_out_of_range" not in f["faults"].split("|") and \
                math.isfinite(f["translation_spread_m"]):
            covered["frames"] += 1
            covered["delta_d_within_2_spreads"] += abs(f["delta_d"] - f["delta_d_gt"]) <= 2 * f["translation_spread_m"]
            covered["delta_theta_within_2_spreads"] += abs(f["delta_theta"] - f["delta_theta_gt"]) <= 2 * f["rotation_spread_rad"]
        if f["delta_d_gt"] < STANDING_M:
            standing["frames"] += 1
            standing["integrated_m"] += abs(f["delta_d"])
            standing["true_m"] += abs(f["delta_d_gt"])
        if f["status"] != "held" and math.isfinite(f["confidence"]):
            c = confidence["standing" if f["delta_d_gt"] < STANDING_M else "moving"]
            c[0] += f["confidence"]
            c[1] += 1
            b = min(max(int(f["confidence"] * CONFIDENCE_BINS), 0), CONFIDENCE_BINS - 1)
            ranked["wrong" if is_wrong(f) else "right"][b] += 1
        flagged = "motion_out_of_range" in f["faults"].split("|")
        fast = f["delta_d_gt"] > translation_top
        sharp = abs(f["delta_theta_gt"]) > rotation_edge
        if fast or sharp:
            ok = True
            if fast:
                ok &= abs(f["delta_d"] - f["delta_d_gt"]) <= 0.1 * f["delta_d_gt"]
            if sharp:
                ok &= abs(f["delta_theta"] - f["delta_theta_gt"]) <= 0.1 * abs(f["delta_theta_gt"])
            beyond["frames"] += 1
            beyond["flagged"] += flagged
            beyond["within_10_percent"] += ok
            beyond["flagged_or_within"] += flagged or ok
        else:
            inside["frames"] += 1
            inside["flagged"] += flagged
        if flagged:
            o = by_origin.setdefault(f["origin"] + "/" + f["status"], {"frames": 0, "abs_d_err": 0.0, "abs_theta_err_deg": 0.0})
            o["frames"] += 1
            o["abs_d_err"] += abs(f["delta_d"] - f["delta_d_gt"])
            o["abs_theta_err_deg"] += math.degrees(abs(f["delta_theta"] - f["delta_theta_gt"]))
    for key, (total, n) in confidence.items():
        standing[f"mean_confidence_{key}"] = total / n if n else None
    for o in by_origin.values():
        o["abs_d_err"] /= o["frames"]
        o["abs_theta_err_deg"] /= o["frames"]
    return {"edges": {"translation_top_m": translation_top, "rotation_edge_deg": math.degrees(rotation_edge)},
            "beyond": beyond, "inside": inside, "flagged_by_origin": by_origin, "two_spread_coverage": covered,
            "standing": standing, "confidence_of_wrong_frames": ranked}


def t_rel(run_dir: str):
    """The run's official t_rel in %, or None without ground truth or with too short a path."""
    m = json_file.load("edge_report", os.path.join(run_dir, "summary.json"), "`fusion run`").get("metrics")
    if not m or m["official"]["segments"] == 0:
        return None
    return m["official"]["t_rel_percent"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="*", help="`fusion run` output folders")
    ap.add_argument("--markdown", metavar="REPORT_JSON", help="print a --json report as a markdown table, and nothing else")
    ap.add_argument("--translation-top", type=float, default=4.0,
                    help="the translation head's top, m (default: the shipped files'; the paper's is 2.7)")
    ap.add_argument("--rotation-edge-deg", type=float, default=10.0,
                    help="the rotation head's edge, degrees (default: the shipped files'; the paper's is 5.6)")
    ap.add_argument("--json", help="write the reports here as JSON")
    a = ap.parse_args()
    if a.markdown:
        print(doc_tables.edges(json_file.load("edge_report", a.markdown, "edge_report.py --json")))
        return
    if not a.runs:
        fail("expected at least one `fusion run` folder (or --markdown REPORT_JSON)")
    if not (a.translation_top > 0 and math.isfinite(a.translation_top)):
        fail(f"--translation-top: expected a finite number > 0, found {a.translation_top}")
    if not (a.rotation_edge_deg > 0 and math.isfinite(a.rotation_edge_deg)):
        fail(f"--rotation-edge-deg: expected a finite number > 0, found {a.rotation_edge_deg}")
    out = {}
    for run in a.runs:
        r = report(read_frames(run), a.translation_top, math.radians(a.rotation_edge_deg))
        r["t_rel_percent"] = t_rel(run)
        out[run] = r
        b, i = r["beyond"], r["inside"]
        print(f"{run}: beyond the heads {b['frames']} frames: flagged {doc_tables.share(b['flagged'], b['frames'])}, "
              f"within 10 % {doc_tables.share(b['within_10_percent'], b['frames'])}, "
              f"flagged or within {doc_tables.share(b['flagged_or_within'], b['frames'])}; "
              f"inside {i['frames']} frames: flagged {doc_tables.share(i['flagged'], i['frames'])}")
        c = r["two_spread_coverage"]
        if c["frames"]:
            print(f"  within two spreads ({c['frames']} estimated unflagged frames): Δd {doc_tables.share(c['delta_d_within_2_spreads'], c['frames'])}, "
                  f"Δθ {doc_tables.share(c['delta_theta_within_2_spreads'], c['frames'])}")
        st = r["standing"]
        if st["frames"]:
            conf = "" if st["mean_confidence_standing"] is None or st["mean_confidence_moving"] is None else \
                f"; mean confidence {st['mean_confidence_standing']:.2f} (moving: {st['mean_confidence_moving']:.2f})"
            print(f"  standing ({st['frames']} frames with a true Δd below {STANDING_M} m): {st['integrated_m']:.2f} m "
                  f"integrated, {st['true_m']:.2f} m true{conf}")
        rk = r["confidence_of_wrong_frames"]
        auc = confidence_auroc(rk["wrong"], rk["right"])
        if auc is not None:
            print(f"  wrong frames {sum(rk['wrong'])} of {sum(rk['wrong']) + sum(rk['right'])}: "
                  f"P(a wrong frame's confidence below a right one's) {auc:.3f}")
        for k, o in sorted(r["flagged_by_origin"].items()):
            print(f"  flagged, {k}: {o['frames']} frames, mean |Δd error| {o['abs_d_err']:.3f} m, "
                  f"mean |Δθ error| {o['abs_theta_err_deg']:.3f}°")
    if a.json:
        json_file.save("edge_report", a.json, out)


if __name__ == "__main__":
    try:
        main()
    except BrokenPipeError:
        sys.exit(1)
