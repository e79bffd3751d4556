#!/usr/bin/env python3
"""The share of a laser layer's returns that hit the ground, in a sequence simulated with
`fusion sim --mark-ground` (ground returns report reflectance 1.0; docs/results.md, "Terrain
returns"). The layer is found as the pre-processing finds it (laser_scan.hpp): rings split at the
azimuth wrap-arounds, the one whose median elevation is nearest 0°.

usage: experiments/terrain_share.py SIM_DIR [SIM_DIR ...] [--every N] [--json OUT]
  SIM_DIR  a `fusion sim --mark-ground` output (SIM_DIR/sequences/NN/velodyne/*.bin)
"""
import argparse
import glob
import json
import os
import sys

import numpy as np


def layer_points(points):
    """points [N, 4] -> the layer's points (the ring with median elevation nearest 0°)."""
    horizontal = np.hypot(points[:, 0], points[:, 1])
    usable = (horizontal > 0.9) & (horizontal < 120.0)
    azimuth = np.degrees(np.arctan2(points[:, 1], points[:, 0]))
    steps = np.diff(azimuth)
    small = steps[np.abs(steps) < 5.0]
    direction = 1.0 if small.size == 0 or np.median(small) >= 0 else -1.0
    rings = np.split(np.arange(len(points)), np.where(direction * steps < -90.0)[0] + 1)
    best, best_elevation = None, None
    for ring in rings:
        ring = ring[usable[ring]]
        if len(ring) < 10:
            continue
        elevation = abs(np.median(np.degrees(np.arctan2(points[ring, 2], horizontal[ring]))))
        if best is None or elevation < best_elevation:
            best, best_elevation = ring, elevation
    return points[best] if best is not None else points[:0]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sims", nargs="+")
    ap.add_argument("--every", type=int, default=5, help="every Nth frame (default 5)")
    ap.add_argument("--json")
    a = ap.parse_args()
    out = {}
    for sim in a.sims:
        scans = sorted(glob.glob(os.path.join(sim, "sequences", "*", "velodyne", "*.bin")))
        if not scans:
            sys.exit(f"{sim}: expected a fusion sim output with sequences/NN/velodyne/*.bin, found none")
        shares, ranges = [], []
        for path in scans[::a.every]:
            points = np.fromfile(path, dtype=np.float32)
            if points.size % 4:
                sys.exit(f"{path}: expected float32 x, y, z, reflectance points, found {points.size} floats")
            layer = layer_points(points.reshape(-1, 4))
            if len(layer) == 0:
                continue
            ground = layer[:, 3] >= 1.0
            shares.append(float(ground.mean()))
            ranges.extend(np.hypot(layer[ground, 0], layer[ground, 1]).tolist())
        if not any(s > 0 for s in shares) and shares:
            print(f"{sim}: no return marked as ground (simulated without --mark-ground?)", file=sys.stderr)
        s = np.array(shares)
        name = os.path.basename(os.path.normpath(sim))
        out[name] = {"frames": len(s), "mean_share": float(s.mean()) if len(s) else None,
                     "median_share": float(np.median(s)) if len(s) else None,
                     "frames_above_20_percent": float((s > 0.2).mean()) if len(s) else None,
                     "median_ground_range_m": float(np.median(ranges)) if ranges else None}
        r = out[name]
        print(f"{name}: {r['frames']} frames, terrain share of the layer's returns mean {r['mean_share']:.3f}, "
              f"median {r['median_share']:.3f}, frames above 20 %: {r['frames_above_20_percent']:.2f}, "
              f"median range of the terrain returns {r['median_ground_range_m'] or 0:.1f} m")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
