#!/usr/bin/env python3
"""Figures of `fusion run` outputs, like the paper's figures 4 and 5, and the confidence check.

    plot.py --gt GT_POSES.txt --name 07 --out-dir DIR LABEL=RUN_DIR [LABEL=RUN_DIR ...]

RUN_DIR is a `fusion run --out` folder (poses.txt, frames.csv). Writes
    DIR/trajectory_<name>.png   the trajectories in the ground plane (x right, z forward) against
                                ground truth, each run integrated by docs/spec.md §7
    DIR/motions_<name>.png      per-frame Δθ (deg) and Δd (m) of each run against ground truth
and prints, per run with a confidence column, how the per-frame error grows as the confidence
falls (frames split into four equal groups by confidence; mean |Δθ̂ − Δθ| and |Δd̂ − Δd| per group,
and the Spearman rank correlation between 1 − confidence and each error). Needs matplotlib and
numpy (Debian: python3-matplotlib, python3-numpy)."""
import argparse
import csv
import os

import numpy as np

from fusionpy import errors


def fail(msg: str) -> None:
    errors.fail("plot.py", msg, status=2)


def read_poses(path: str) -> np.ndarray:
    """KITTI poses file -> [N, 3, 4]."""
    if not os.path.isfile(path):
        fail(f"{path}: expected a KITTI poses file, found nothing")
    rows = []
    with open(path) as fh:
        for n, line in enumerate(fh, 1):
            if not line.strip():
                continue
            v = line.split()
            if len(v) != 12:
                fail(f"{path}: line {n}: expected 12 numbers, found {len(v)}")
            try:
                rows.append([float(x) for x in v])
            except ValueError:
                fail(f"{path}: line {n}: expected numbers, found {line.strip()[:60]!r}")
    if not rows:
        fail(f"{path}: expected poses, found an empty file")
    return np.array(rows).reshape(-1, 3, 4)


def read_frames(path: str) -> dict:
    """frames.csv of `fusion run` -> columns as arrays (numbers where they parse)."""
    if not os.path.isfile(path):
        fail(f"{path}: expected the frames.csv of `fusion run`, found nothing")
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        fail(f"{path}: expected one row per frame pair, found none")
    need = ("frame", "delta_d", "delta_theta", "delta_d_gt", "delta_theta_gt")
    for k in need:
        if k not in rows[0]:
            fail(f"{path}: column {k!r}: expected, found columns {list(rows[0])}")
    cols = {}
    for k in rows[0]:
        vals = [r[k] for r in rows]
        try:
            cols[k] = np.array([float(v) if v != "" else np.nan for v in vals])
        except ValueError:
            cols[k] = np.array(vals)
    return cols


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    ra = np.argsort(np.argsort(a)).astype(float)
    rb = np.argsort(np.argsort(b)).astype(float)
    if ra.std() == 0 or rb.std() == 0:
        return float("nan")
    return float(np.corrcoef(ra, rb)[0, 1])


def confidence_table(label: str, name: str, f: dict) -> None:
    if "confidence" not in f or "status" not in f or np.isnan(f["delta_d_gt"]).all():
        return
    est = np.array([s != "held" and s != "icp" for s in f["status"]])
    if est.sum() < 8:
        return
    conf = f["confidence"][est]
    er = np.degrees(np.abs(f["delta_theta"][est] - f["delta_theta_gt"][est]))
    et = np.abs(f["delta_d"][est] - f["delta_d_gt"][est])
    order = np.argsort(-conf)  # most confident first
    groups = np.array_split(order, 4)
    print(f"{label} ({name}): per-frame error by confidence quartile (most confident first), {est.sum()} estimated frames")
    print("  confidence range    | mean |dtheta err| deg | mean |dd err| m")
    for g in groups:
        print(f"  {conf[g].min():.3f} .. {conf[g].max():.3f}    | {er[g].mean():21.4f} | {et[g].mean():.4f}")
    print(f"  Spearman(1 - confidence, |dtheta err|) = {spearman(-conf, er):.3f}; "
          f"Spearman(1 - confidence, |dd err|) = {spearman(-conf, et):.3f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", metavar="LABEL=RUN_DIR")
    ap.add_argument("--gt", required=True, help="ground-truth KITTI poses of the sequence")
    ap.add_argument("--name", required=True, help="sequence name for titles and file names (e.g. 07)")
    ap.add_argument("--out-dir", required=True)
    args = ap.parse_args(argv)
    runs = []
    for spec in args.runs:
        if "=" not in spec:
            fail(f"{spec!r}: expected LABEL=RUN_DIR")
        label, d = spec.split("=", 1)
        runs.append((label, read_poses(os.path.join(d, "poses.txt")), read_frames(os.path.join(d, "frames.csv"))))
    gt = read_poses(args.gt)
    for label, p, _ in runs:
        if len(p) != len(gt):
            fail(f"{label}: poses.txt: expected {len(gt)} poses (as {args.gt}), found {len(p)}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(args.out_dir, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.plot(gt[:, 0, 3], gt[:, 2, 3], "k-", lw=2, label="ground truth")
    for label, p, _ in runs:
        ax.plot(p[:, 0, 3], p[:, 2, 3], lw=1.2, label=label)
    ax.plot([0], [0], "ko")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(f"trajectory, sequence generated along KITTI {args.name}")
    tpath = os.path.join(args.out_dir, f"trajectory_{args.name}.png")
    fig.tight_layout()
    fig.savefig(tpath, dpi=110)
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    f0 = runs[0][2]
    a1.plot(f0["frame"], np.degrees(f0["delta_theta_gt"]), "k-", lw=1.5, label="ground truth")
    a2.plot(f0["frame"], f0["delta_d_gt"], "k-", lw=1.5, label="ground truth")
    for label, _, f in runs:
        a1.plot(f["frame"], np.degrees(f["delta_theta"]), lw=0.8, label=label)
        a2.plot(f["frame"], f["delta_d"], lw=0.8, label=label)
    a1.set_ylabel("Δθ (deg)")
    a2.set_ylabel("Δd (m)")
    a2.set_xlabel("frame")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    a1.set_title(f"per-frame motion, sequence generated along KITTI {args.name}")
    mpath = os.path.join(args.out_dir, f"motions_{args.name}.png")
    fig.tight_layout()
    fig.savefig(mpath, dpi=110)
    plt.close(fig)
    print(f"wrote {tpath}, {mpath}")
    for label, _, f in runs:
        confidence_table(label, args.name, f)


if __name__ == "__main__":
    main()
