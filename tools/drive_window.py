"""The window of a KITTI poses file with the most fast frames: the poses of a long procedural drive
cut to the FRAMES that best cover highway speeds, for tools/make_kitti_split.sh's camera-long drives.

    /usr/bin/python3 tools/drive_window.py POSES FRAMES [--fast 1.85] > WINDOW.txt

A frame is fast when its step to the next pose exceeds --fast metres (KITTI 01 has 71 % of its
frames above 1.85 m/frame, the KITTI training trajectories none). The window is the first of the
FRAMES-pose windows with the most fast steps; its lines are printed unchanged. Standard library
only: the python3 first on PATH has no numpy.
"""
import argparse
import math
import sys

from fusionpy import errors, kitti_poses


def fail(msg: str) -> None:
    errors.fail("drive_window", msg)


def read_positions(path: str):
    """The lines of a KITTI poses file and their positions (x, y, z) = entries 3, 7, 11."""
    lines, poses = kitti_poses.read_poses("drive_window", path)
    return lines, [(v[3], v[7], v[11]) for v in poses]


def best_window(positions, frames: int, fast: float) -> int:
    """Index of the first window of `frames` poses with the most steps longer than `fast` m."""
    steps = [math.dist(a, b) > fast for a, b in zip(positions, positions[1:])]
    count = sum(steps[:frames - 1])
    best, best_start = count, 0
    for start in range(1, len(positions) - frames + 1):
        count += steps[start + frames - 2] - steps[start - 1]
        if count > best:
            best, best_start = count, start
    return best_start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("poses")
    ap.add_argument("frames", type=int)
    ap.add_argument("--fast", type=float, default=1.85, help="metres per frame (default 1.85)")
    args = ap.parse_args()
    lines, positions = read_positions(args.poses)
    if args.frames < 2 or args.frames > len(lines):
        fail(f"FRAMES: expected 2 .. {len(lines)} (the poses in {args.poses}), found {args.frames}")
    start = best_window(positions, args.frames, args.fast)
    sys.stdout.write("\n".join(lines[start:start + args.frames]) + "\n")


if __name__ == "__main__":
    main()
