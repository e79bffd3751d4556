"""A KITTI trajectory driven FACTOR times faster: the same road (its curves, its grades, its
elevation), sampled every FACTOR frames of the original, for validation worlds at highway speed.

    /usr/bin/python3 tools/speed_up_trajectory.py POSES FACTOR > FASTER.txt

Why (docs/results.md): the test trajectory 01 is the only real KITTI drive at highway
speed (71 % of its frames above 1.85 m/frame) and the simulator builds highway scenes only above
16 m/s. The procedural highway drives are flat; 01 climbs and descends 66 m. The validation
trajectory 04 (a straight road with a 2 % grade) driven 1.65 times faster (the validation part of
tools/make_kitti_split.sh) reaches 01's speeds on a real road profile, and so does 06 at 1.75.

Output pose j is the original trajectory at time t = j * FACTOR (in frames), for every t up to the
last pose: the translation interpolated linearly between poses floor(t) and floor(t) + 1, the
rotation by spherical linear interpolation of their unit quaternions. FACTOR 1 returns the poses,
an integer FACTOR every FACTOR-th pose (both byte for byte in value). Standard library only (the
python3 first on PATH has no numpy).
"""
import argparse
import math

from fusionpy import errors, kitti_poses


def fail(msg: str) -> None:
    errors.fail("speed_up_trajectory", msg)


def rotation_to_quaternion(r):
    """Row-major 3x3 rotation -> unit quaternion (w, x, y, z), w >= 0 (Shepperd's method)."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = r
    trace = m00 + m11 + m22
    if trace > 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = (0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    elif m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        q = ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    elif m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        q = ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        q = ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
    norm = math.sqrt(sum(c * c for c in q))
    q = tuple(c / norm for c in q)
    return q if q[0] >= 0 else tuple(-c for c in q)


def quaternion_to_rotation(q):
    """Unit quaternion (w, x, y, z) -> row-major 3x3 rotation."""
    w, x, y, z = q
    return (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))


def slerp(a, b, s: float):
    """Spherical linear interpolation from unit quaternion a (s = 0) to b (s = 1), the short way."""
    dot = sum(p * q for p, q in zip(a, b))
    if dot < 0:
        b, dot = tuple(-c for c in b), -dot
    if dot > 0.9995:  # nearly equal: linear, renormalised
        q = tuple(p + s * (q - p) for p, q in zip(a, b))
    else:
        theta = math.acos(dot)
        wa, wb = math.sin((1 - s) * theta) / math.sin(theta), math.sin(s * theta) / math.sin(theta)
        q = tuple(wa * p + wb * q for p, q in zip(a, b))
    norm = math.sqrt(sum(c * c for c in q))
    return tuple(c / norm for c in q)


def pose_at(poses, t: float):
    """The trajectory at fractional frame t (0 <= t <= len(poses) - 1), 12 numbers [R | t]."""
    i = min(int(math.floor(t)), len(poses) - 1)
    s = t - i
    if s < 1e-9 or i == len(poses) - 1:
        return list(poses[i])
    a, b = poses[i], poses[i + 1]
    rot = lambda v: (v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10])
    r = quaternion_to_rotation(slerp(rotation_to_quaternion(rot(a)), rotation_to_quaternion(rot(b)), s))
    out = [0.0] * 12
    for row in range(3):
        for col in range(3):
            out[4 * row + col] = r[3 * row + col]
        out[4 * row + 3] = a[4 * row + 3] + s * (b[4 * row + 3] - a[4 * row + 3])
    return out


def speed_up(poses, factor: float):
    """The poses at times 0, factor, 2 factor, ... up to the last pose."""
    count = int(math.floor((len(poses) - 1) / factor + 1e-9)) + 1
    return [pose_at(poses, j * factor) for j in range(count)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("poses", help="a KITTI poses file")
    ap.add_argument("factor", help="how many times faster (> 0; 1.65 takes 04 to 01's speeds)")
    args = ap.parse_args()
    try:
        factor = float(args.factor)
    except ValueError:
        fail(f"FACTOR: expected a number > 0, found {args.factor!r}")
    if not (math.isfinite(factor) and factor > 0):
        fail(f"FACTOR: expected a number > 0, found {args.factor!r}")
    _, poses = kitti_poses.read_poses("speed_up_trajectory", args.poses)
    faster = speed_up(poses, factor)
    if len(faster) < 2:
        fail(f"{args.poses}: expected at least 2 poses after speeding {len(poses)} poses up {factor}x, found {len(faster)}")
    kitti_poses.write_poses(faster)


if __name__ == "__main__":
    main()
