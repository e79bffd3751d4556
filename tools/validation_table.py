#!/usr/bin/env python3
"""The validation table of tools/evaluate_validation.sh (markdown): per model and validation
sequence, the KITTI drift (official t_rel, r_rel), the per-frame σ_r and σ_t, and the signed biases
that integration turns into drift, from each run's frames.csv:
  heading bias        mean (estimated - true) Δθ over all frames, millidegrees a frame;
  straight bias       the same over straight moving frames (|true Δθ| < 0.11°, true Δd > 0.3 m);
  rotation scale      least-squares slope of estimated against true Δθ (1: no shrinkage);
  turn scale          Σ sign(true) · estimated Δθ / Σ |true Δθ| over the turning frames (|true Δθ| > 1°):
                      0.95 reads the turns 5 % short, which integration turns into heading drift;
  distance scale      Σ estimated Δd / Σ true Δd;
  slow bias           mean (estimated - true) Δd over the slow moving frames (0.05 m ≤ true Δd < 0.5 m),
                      millimetres: where an uncertain model falls back toward its label prior (~0.7 m).

    validation_table.py OUT MODEL [MODEL ...]   reads OUT/eval_<MODEL>.json, OUT/<MODEL>/<name>/frames.csv
"""
import csv
import math
import os
import sys

from fusionpy import errors, json_file

STRAIGHT_DEG, MOVING_M, TURNING_DEG = 0.11, 0.3, 1.0
SLOW_M = (0.05, 0.5)


def fail(msg: str) -> None:
    errors.fail("validation_table.py", msg, status=2)


def load_json(path: str) -> dict:
    return json_file.load("validation_table.py", path, "tools/evaluate_validation.sh", status=2)


def biases(path: str) -> dict:
    """Signed biases of one run's frames.csv (delta_d, delta_theta: the motion the trajectory integrates)."""
    if not os.path.isfile(path):
        fail(f"{path}: expected the frames.csv of `fusion run`, found nothing")
    need = ("delta_theta", "delta_theta_gt", "delta_d", "delta_d_gt")
    with open(path) as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in need if c not in (reader.fieldnames or [])]
        if missing:
            fail(f"{path}: expected the columns {', '.join(need)}, found no {', '.join(missing)}")
        rows = [[float(r[c]) for c in need] for r in reader]
    if not rows:
        fail(f"{path}: expected at least one frame, found none")
    est, gt = [math.degrees(r[0]) for r in rows], [math.degrees(r[1]) for r in rows]
    err = [e - g for e, g in zip(est, gt)]
    straight = [x for x, g, r in zip(err, gt, rows) if abs(g) < STRAIGHT_DEG and r[3] > MOVING_M]
    mg, me = sum(gt) / len(gt), sum(est) / len(est)
    var = sum((g - mg) ** 2 for g in gt)
    slope = sum((g - mg) * (e - me) for g, e in zip(gt, est)) / var if var > 0 else float("nan")
    dist = sum(r[3] for r in rows)
    turning = [(e, g) for e, g in zip(est, gt) if abs(g) > TURNING_DEG]
    turned = sum(abs(g) for _, g in turning)
    slow = [r[2] - r[3] for r in rows if SLOW_M[0] <= r[3] < SLOW_M[1]]
    return {"heading": 1000 * sum(err) / len(err),
            "straight": 1000 * sum(straight) / len(straight) if straight else float("nan"),
            "slope": slope, "scale": sum(r[2] for r in rows) / dist if dist > 0 else float("nan"),
            "turn": sum(e if g > 0 else -e for e, g in turning) / turned if turning else float("nan"),
            "slow": 1000 * sum(slow) / len(slow) if slow else float("nan")}


def main() -> None:
    if len(sys.argv) < 3:
        fail("usage: validation_table.py OUT MODEL [MODEL ...]")
    out, models = sys.argv[1], sys.argv[2:]
    print("| model | sequence | t_rel % | r_rel °/100 m | σ_r ° | σ_t m | heading bias m° | straight bias m° | rotation scale | turn scale | distance scale | slow bias mm |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for m in models:
        ev = load_json(os.path.join(out, f"eval_{m}.json"))
        for seq in ev["sequences"]:
            name = os.path.basename(os.path.dirname(seq["estimate"]))
            b = biases(os.path.join(out, m, name, "frames.csv"))
            o = seq["official"]
            print(f"| {m} | {name} | {o['t_rel_percent']:.2f} | {o['r_rel_deg_per_100m']:.2f} | {seq['sigma_r_deg']:.4f} | "
                  f"{seq['sigma_t_m']:.4f} | {b['heading']:+.1f} | {b['straight']:+.1f} | {b['slope']:.4f} | {b['turn']:.4f} | {b['scale']:.4f} | {b['slow']:+.1f} |")
        p = ev["pooled"]
        print(f"| {m} | pooled | {p['official']['t_rel_percent']:.2f} | {p['official']['r_rel_deg_per_100m']:.2f} | "
              f"{p['sigma_r_deg']:.4f} | {p['sigma_t_m']:.4f} | | | | | | |")


if __name__ == "__main__":
    main()
