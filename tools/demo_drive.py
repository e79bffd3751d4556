#!/usr/bin/env python3
"""The demo's drive: a scripted 10 Hz trajectory with what odometry gets wrong, as KITTI poses.

    start from rest, speed up to 8 m/s, a 90° left turn, brake to a stop and stand for 3 s, pull
    away, a 90° right turn, speed up to 30 m/s (108 km/h: 3 m a frame, beyond the paper's 2.7 m
    translation head) on a straight and hold it, an S-bend, slow down

`fusion sim --poses` builds a world around it (streets along the path) and renders it, so the demo's
plots show each model and ICP through turns, a stop and speed changes. Poses are KITTI's: camera 0
of frame i in the frame of camera 0 at frame 0 (x right, y down, z forward), one line of 12 numbers
(R | t) per frame; a heading θ turns the forward axis to (sin θ, 0, cos θ), so θ grows turning
right (docs/spec.md §7). Standard library only (the demo runs it with any python3).
Usage: tools/demo_drive.py OUT.txt [FRAMES]   (default 300; the script stretches to FRAMES)
"""

import math
import sys

from fusionpy import errors

# (frames at 300, speed at the end of the segment in m/s, heading change over the segment in deg)
SEGMENTS = [
    (20, 8.0, 0.0),      # pull away from rest
    (35, 8.0, 0.0),      # straight
    (30, 6.0, -90.0),    # left turn
    (30, 0.0, 0.0),      # brake to a stop
    (30, 0.0, 0.0),      # stand for 3 s
    (25, 7.0, 0.0),      # pull away
    (30, 7.0, 90.0),     # right turn
    (25, 30.0, 0.0),     # speed up on a straight to 108 km/h
    (15, 30.0, 0.0),     # hold it: 3 m a frame, beyond the paper's 2.7 m head
    (40, 12.0, 0.0),     # S-bend: heading changes below
    (20, 6.0, 0.0),      # slow down
]
S_BEND_DEG = 10.0        # the S-bend's amplitude (left then right, back to the same heading)


def poses(frames: int) -> list:
    total = sum(n for n, _, _ in SEGMENTS)
    scale = frames / total
    x = z = theta = 0.0
    speed = 0.0
    out = [(x, z, theta)]
    done = 0
    for index, (n, v_end, turn_deg) in enumerate(SEGMENTS):
        steps = max(1, round(n * scale)) if index < len(SEGMENTS) - 1 else frames - 1 - done
        v_start = speed
        for k in range(steps):
            u = (k + 1) / steps
            speed = v_start + (v_end - v_start) * u
            dtheta = math.radians(turn_deg) / steps
            if index == 8:   # S-bend: sin-shaped heading, net 0
                dtheta = math.radians(S_BEND_DEG) * 2 * math.pi / steps * math.cos(2 * math.pi * u)
            d = speed * 0.1
            theta += dtheta
            x += d * math.sin(theta)
            z += d * math.cos(theta)
            out.append((x, z, theta))
        done += steps
        if done >= frames - 1:
            break
    return out[:frames]


def main() -> None:
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__.strip().splitlines()[-1])
    frames = int(sys.argv[2]) if len(sys.argv) == 3 else 300
    if frames < 50:
        errors.fail("demo_drive", f"FRAMES: expected >= 50, found {frames}")
    with open(sys.argv[1], "w") as f:
        for x, z, th in poses(frames):
            c, s = math.cos(th), math.sin(th)
            # R = rotation about y by theta: columns x' = (c, 0, -s), y' = (0, 1, 0), z' = (s, 0, c)
            row = (c, 0.0, s, x, 0.0, 1.0, 0.0, 0.0, -s, 0.0, c, z)
            f.write(" ".join(f"{v:.9e}" for v in row) + "\n")


if __name__ == "__main__":
    main()
