"""A KITTI trajectory laid flat: the same path on the map (its curves, its headings, its speed), with
no elevation, pitch or roll, so that the simulator builds the same kind of world around it on level
ground.

    /usr/bin/python3 tools/flatten_trajectory.py POSES > FLAT.txt

Why (docs/results.md, "Known limits"): along KITTI 01 driven 1.5x faster the networks read the
straight highway frames 10-20 % short, and the validation worlds at the same speeds (04, nearly
level) are read within a few per cent. The same drive laid flat, in the same world seed, separates
the road's relief (grades, crests, the terrain they bring into the horizontal laser layer) from
everything else (the speed, the scene, the bends).

Each pose [R | t] (camera frame: x right, y down, z forward) becomes [R_y(yaw) | (t_x, 0, t_z)],
yaw = atan2(R_02, R_22), the heading of the camera's forward axis projected on the ground plane.
The planar path, and so each step's heading change, is kept; each step's length loses its vertical
part (under 0.1 % on a 4 % grade). Standard library only.
"""
import argparse
import math

from fusionpy import errors, kitti_poses


def flatten_pose(v):
    """[R | t] (12 numbers, row-major 3x4) -> [R_y(yaw) | (t_x, 0, t_z)]."""
    forward_x, forward_z = v[2], v[10]          # R's third column, x and z
    if math.hypot(forward_x, forward_z) < 1e-9:
        errors.fail("flatten_trajectory", "a pose looks straight up or down (its forward axis has no "
                    "horizontal part): expected a ground vehicle's trajectory")
    yaw = math.atan2(forward_x, forward_z)
    c, s = math.cos(yaw), math.sin(yaw)
    return [c, 0.0, s, v[3],
            0.0, 1.0, 0.0, 0.0,
            -s, 0.0, c, v[11]]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("poses", help="a KITTI poses file")
    args = ap.parse_args()
    _, poses = kitti_poses.read_poses("flatten_trajectory", args.poses)
    kitti_poses.write_poses(flatten_pose(v) for v in poses)


if __name__ == "__main__":
    main()
