"""A trajectory given a road relief: the same path on the map (its curves, headings and speeds),
climbing and descending along a smooth height profile, the car pitched with the road, so that the
simulator builds hills, crests and dips around it.

    /usr/bin/python3 tools/add_relief.py POSES --seed S [--max-grade G] > HILLY.txt

Why (docs/results.md, "The fast highway's relief"): along KITTI 01 driven 1.5x faster the networks
read the straight highway frames 10 % short, and the same drive laid flat is read within 1 %. The
procedural drives of the simulator are flat, so no training pair shows a highway's relief at speed;
this gives them one.

The profile is a sum of four sines of the planar arc length s, wavelengths 300-1500 m drawn from the
seed with random phases, scaled so that the steepest grade over the first 3 km is G (default 0.07:
KITTI 01's highway climbs and descends 3.2 % on average, steepest 9 %): h(s) = A sum_k a_k
sin(2 pi s / L_k + phi_k), h(0) shifted to 0. Beyond 3 km a grade may exceed G, up to the four
terms' sum, about twice it. Each pose is first laid flat
(tools/flatten_trajectory.py: yaw kept, pitch and roll dropped) and then becomes
[R_y(yaw) R_x(theta) | (t_x, -h(s), t_z)] (camera frame: x right, y down, z forward), theta =
atan(dh/ds) the road's pitch (nose up when climbing). Standard library only.
"""
import argparse
import math
import random

from fusionpy import errors, kitti_poses

import flatten_trajectory

WAVELENGTHS_M = (300.0, 1500.0)
TERMS = 4


def fail(msg: str) -> None:
    errors.fail("add_relief", msg)


def profile(seed: int, max_grade: float):
    """(h, dh/ds) as functions of the arc length, the steepest |dh/ds| over the first 3 km = max_grade."""
    rng = random.Random(seed)
    terms = [(rng.uniform(0.5, 1.0), rng.uniform(*WAVELENGTHS_M), rng.uniform(0.0, 2.0 * math.pi)) for _ in range(TERMS)]
    slope = lambda s: sum(a * 2.0 * math.pi / w * math.cos(2.0 * math.pi * s / w + p) for a, w, p in terms)
    steepest = max(abs(slope(float(s))) for s in range(0, 3000, 5))
    scale = max_grade / steepest
    h0 = sum(a * math.sin(p) for a, _, p in terms)
    height = lambda s: scale * (sum(a * math.sin(2.0 * math.pi * s / w + p) for a, w, p in terms) - h0)
    return height, lambda s: scale * slope(s)


def add_relief(poses, seed: int, max_grade: float):
    """Every pose laid flat, then lifted to h(s) and pitched with the road."""
    height, grade = profile(seed, max_grade)
    out, s, prev = [], 0.0, None
    for v in poses:
        flat = flatten_trajectory.flatten_pose(v)
        x, z = flat[3], flat[11]
        if prev is not None:
            s += math.hypot(x - prev[0], z - prev[1])
        prev = (x, z)
        c, sn = flat[0], flat[2]                     # R_y(yaw): cos, sin
        theta = math.atan(grade(s))
        ct, st = math.cos(theta), math.sin(theta)
        # R_y(yaw) @ R_x(theta), R_x(t) = [[1, 0, 0], [0, cos t, -sin t], [0, sin t, cos t]]
        out.append([c, sn * st, sn * ct, x,
                    0.0, ct, -st, -height(s),
                    -sn, c * st, c * ct, z])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("poses", help="a KITTI poses file")
    ap.add_argument("--seed", type=int, required=True, help="the profile's seed")
    ap.add_argument("--max-grade", default="0.07", help="the steepest grade over the first 3 km, 0 < G <= 0.15 (default 0.07)")
    args = ap.parse_args()
    try:
        max_grade = float(args.max_grade)
    except ValueError:
        fail(f"--max-grade: expected a number in (0, 0.15], found {args.max_grade!r}")
    if not (math.isfinite(max_grade) and 0.0 < max_grade <= 0.15):
        fail(f"--max-grade: expected a number in (0, 0.15], found {args.max_grade!r}")
    _, poses = kitti_poses.read_poses("add_relief", args.poses)
    kitti_poses.write_poses(add_relief(poses, args.seed, max_grade))


if __name__ == "__main__":
    main()
