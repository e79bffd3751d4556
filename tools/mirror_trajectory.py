"""The left-right mirror image of a KITTI trajectory: every left turn becomes a right turn of the
same size, the distances stay, so that the simulator can drive it in a world of its own.

    /usr/bin/python3 tools/mirror_trajectory.py POSES > MIRRORED.txt

Why (docs/training.md): flipping the scans and images of a recorded pair (train.py --mirror) also
flips what no real recording flips: the side of the road the car drives on (right-hand traffic in
every simulated world) and the direction the laser sweeps (clockwise, with its motion distortion).
A network trained that way learns to be mirror-symmetric and reads the asymmetry of a real
right-hand street as a small turn. Mirroring the trajectory instead and building a fresh world
around it balances the turns and keeps the physics: the car still drives on the right and the
laser still sweeps clockwise.

The mirror is the reflection M = diag(-1, 1, 1) of the camera frame's x axis (right): each pose
[R | t] becomes [M R M | M t], a proper rotation again, so the heading change of every step is
negated and its length kept. Standard library only.
"""
import argparse

from fusionpy import kitti_poses

MIRROR = (-1.0, 1.0, 1.0)  # the diagonal of M


def mirror_pose(v):
    """[R | t] (12 numbers, row-major 3x4) -> [M R M | M t]."""
    out = list(v)
    for row in range(3):
        for col in range(3):
            out[4 * row + col] = v[4 * row + col] * MIRROR[row] * MIRROR[col]
        out[4 * row + 3] = v[4 * row + 3] * MIRROR[row]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("poses", help="a KITTI poses file")
    args = ap.parse_args()
    _, poses = kitti_poses.read_poses("mirror_trajectory", args.poses)
    kitti_poses.write_poses(mirror_pose(v) for v in poses)


if __name__ == "__main__":
    main()
