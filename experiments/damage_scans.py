"""Damaged laser scans, and how a `fusion run` treated the frame pairs that touch them.

    PYTHONPATH=tools python3 experiments/damage_scans.py make SRC_ROOT NN OUT_ROOT [--glitch K] [--millimetres K] [--seed S]
    PYTHONPATH=tools python3 experiments/damage_scans.py report RUN_DIR OUT_ROOT/damage.json [--json REPORT]
    PYTHONPATH=tools python3 experiments/damage_scans.py thin SRC_ROOT NN OUT_ROOT --keep F [--seed S]

make: copies SRC_ROOT/sequences/NN and SRC_ROOT/poses/NN.txt to OUT_ROOT (hard links where the file
system allows, copies otherwise) and damages K scans each way, at frames drawn with the seed (never
frame 0, never two damaged scans in a row): `glitch`, one return moved to a million times its range
(what a bad packet or a bit flip in a range does); `millimetres`, every coordinate times 1000 (a
driver that delivers millimetres). The damaged frames go to OUT_ROOT/damage.json.

thin: the same copy with every scan thinned, each point kept with probability F (a sparser sensor,
or a scan that lost returns): what OdometerConfig::min_laser_bins is measured on.

report: a pair touches a damaged scan when either of its frames is damaged. For those pairs, the
share within 0.1 m and 0.2 degrees of the truth or flagged (any fault in frames.csv); for the clean
pairs, the share flagged. Standard library only (the python3 first on PATH has no numpy).
"""
import argparse
import array
import math
import os
import random
import sys

from fusionpy import errors, json_file, run_files
from fusionpy.sequence_copy import copy_sequence


def fail(msg: str) -> None:
    errors.fail("damage_scans", msg)


def read_points(path: str) -> array.array:
    a = array.array("f")
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        fail(f"{path}: cannot read ({e.strerror})")
    if len(data) % 16 != 0 or not data:
        fail(f"{path}: expected points of 4 float32 (a size that is a non-zero multiple of 16 bytes), found {len(data)} bytes")
    a.frombytes(data)
    if sys.byteorder != "little":
        a.byteswap()
    return a


def write_points(path: str, a: array.array) -> None:
    if sys.byteorder != "little":
        a = array.array("f", a)
        a.byteswap()
    with open(path, "wb") as f:
        f.write(a.tobytes())


def make(a) -> None:
    src = os.path.join(a.src_root, "sequences", a.sequence)
    velodyne = os.path.join(src, "velodyne")
    if not os.path.isdir(velodyne):
        fail(f"{velodyne}: expected the scans of a sequence, found no folder")
    if os.path.exists(a.out_root):
        fail(f"{a.out_root}: expected a new folder, found one that exists (nothing is overwritten)")
    frames = len([f for f in os.listdir(velodyne) if f.endswith(".bin")])
    wanted = a.glitch + a.millimetres
    if a.glitch < 0 or a.millimetres < 0 or wanted > (frames - 1) // 2:
        fail(f"--glitch / --millimetres: expected counts >= 0 with at most {(frames - 1) // 2} damaged scans in all "
             f"(never frame 0, never two in a row, {frames} frames), found {a.glitch} + {a.millimetres}")
    rng = random.Random(a.seed)
    chosen = []
    while len(chosen) < wanted:
        f = rng.randrange(1, frames)
        if all(abs(f - c) > 1 for c in chosen):
            chosen.append(f)
    kinds = {f: ("glitch" if k < a.glitch else "millimetres") for k, f in enumerate(chosen)}
    dst = copy_sequence(a.src_root, a.sequence, a.out_root)
    for f, kind in sorted(kinds.items()):
        path = os.path.join(dst, "velodyne", f"{f:06d}.bin")
        p = read_points(path)
        if kind == "glitch":
            i = rng.randrange(len(p) // 4)
            for c in range(3):
                p[4 * i + c] *= 1e6
        else:
            for i in range(0, len(p), 4):
                for c in range(3):
                    p[i + c] *= 1000.0
        os.unlink(path)  # a hard link to the source: write a file of its own
        write_points(path, p)
    json_file.save("damage_scans", os.path.join(a.out_root, "damage.json"),
                   {"sequence": a.sequence, "frames": {str(k): v for k, v in sorted(kinds.items())}})
    print(f"{a.out_root}: {a.glitch} glitched and {a.millimetres} millimetre scans of {frames}, at frames "
          f"{', '.join(str(k) for k in sorted(kinds))}")


def thin(a) -> None:
    src = os.path.join(a.src_root, "sequences", a.sequence)
    if not os.path.isdir(os.path.join(src, "velodyne")):
        fail(f"{src}/velodyne: expected the scans of a sequence, found no folder")
    if not 0.0 < a.keep <= 1.0:
        fail(f"--keep: expected a probability in (0, 1], found {a.keep}")
    if os.path.exists(a.out_root):
        fail(f"{a.out_root}: expected a new folder, found one that exists (nothing is overwritten)")
    rng = random.Random(a.seed)
    dst = copy_sequence(a.src_root, a.sequence, a.out_root)
    velodyne = os.path.join(dst, "velodyne")
    for name in sorted(os.listdir(velodyne)):
        path = os.path.join(velodyne, name)
        p = read_points(path)
        kept = array.array("f")
        for i in range(0, len(p), 4):
            if rng.random() < a.keep:
                kept.extend(p[i:i + 4])
        os.unlink(path)
        write_points(path, kept)
    print(f"{a.out_root}: every scan thinned to {a.keep:g} of its points")


def report(a) -> None:
    try:
        damaged = {int(k): v for k, v in json_file.load("damage_scans", a.damage, "`damage_scans.py make`")["frames"].items()}
    except (KeyError, ValueError, AttributeError):
        fail(f"{a.damage}: expected the damage.json of `damage_scans.py make` (frames: frame -> kind), found another JSON")
    path, rows = run_files.frame_rows("damage_scans", a.run_dir)
    out = {"touching": {"pairs": 0, "flagged": 0, "accurate": 0, "flagged_or_accurate": 0, "worst_unflagged": []},
           "clean": {"pairs": 0, "flagged": 0}}
    for n, r in enumerate(rows, start=2):
        try:
            i = int(r["frame"])
            d_err = abs(float(r["delta_d"]) - float(r["delta_d_gt"]))
            th_err = math.degrees(abs(float(r["delta_theta"]) - float(r["delta_theta_gt"])))
        except (KeyError, ValueError):
            fail(f"{path}: line {n}: expected frame, delta_d, delta_theta and the ground truth (a sequence with poses)")
        flagged = r["faults"] != "none"
        if i in damaged or i - 1 in damaged:
            t = out["touching"]
            accurate = d_err <= 0.1 and th_err <= 0.2
            t["pairs"] += 1
            t["flagged"] += flagged
            t["accurate"] += accurate
            t["flagged_or_accurate"] += flagged or accurate
            if not flagged and not accurate:
                t["worst_unflagged"].append({"frame": i, "delta_d_error_m": d_err, "delta_theta_error_deg": th_err})
        else:
            out["clean"]["pairs"] += 1
            out["clean"]["flagged"] += flagged
    official = json_file.load("damage_scans", os.path.join(a.run_dir, "summary.json"), "`fusion run`").get("metrics", {}).get("official")
    out["t_rel_percent"] = official["t_rel_percent"] if official and official["segments"] else None
    t, c = out["touching"], out["clean"]
    print(f"{a.run_dir}: {t['pairs']} pairs touch a damaged scan: {t['flagged']} flagged, {t['accurate']} within 0.1 m "
          f"and 0.2 deg, {t['flagged_or_accurate']} flagged or within; {c['pairs']} clean pairs: {c['flagged']} flagged; "
          f"t_rel {out['t_rel_percent']} %")
    for w in t["worst_unflagged"]:
        print(f"  unflagged and off: frame {w['frame']}: {w['delta_d_error_m']:.3f} m, {w['delta_theta_error_deg']:.3f} deg")
    if a.json:
        json_file.save("damage_scans", a.json, out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    m = sub.add_parser("make", help="a damaged copy of a sequence")
    m.add_argument("src_root")
    m.add_argument("sequence")
    m.add_argument("out_root")
    m.add_argument("--glitch", type=int, default=10, help="scans with one return at a million times its range")
    m.add_argument("--millimetres", type=int, default=5, help="scans in millimetres")
    m.add_argument("--seed", type=int, default=0)
    r = sub.add_parser("report", help="how a run treated the pairs that touch a damaged scan")
    r.add_argument("run_dir")
    r.add_argument("damage")
    r.add_argument("--json")
    t = sub.add_parser("thin", help="a copy of a sequence with every scan thinned")
    t.add_argument("src_root")
    t.add_argument("sequence")
    t.add_argument("out_root")
    t.add_argument("--keep", type=float, required=True, help="the probability that a point is kept")
    t.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    {"make": make, "thin": thin, "report": report}[a.command](a)


if __name__ == "__main__":
    main()
