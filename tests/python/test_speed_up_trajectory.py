"""tools/speed_up_trajectory.py: a trajectory driven FACTOR times faster keeps the road (factor 1
and integer factors return original poses), scales every step of a steady drive by FACTOR, stays a
proper rotation between poses, and refuses a bad factor or poses file with an error that names it.
Run: /usr/bin/python3 -m pytest tests/python
"""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

import speed_up_trajectory
from test_mirror_trajectory import drive, heading_changes

TOOL = Path(__file__).resolve().parents[2] / "tools" / "speed_up_trajectory.py"


def faster(poses: np.ndarray, factor: float) -> np.ndarray:
    flat = [list(p.reshape(-1)) for p in poses]
    return np.array([np.array(v).reshape(3, 4) for v in speed_up_trajectory.speed_up(flat, factor)])


def steady_drive(steps: int, step_m: float, yaw_rad: float, climb: float) -> np.ndarray:
    """Constant speed, constant turn rate and constant grade: what speeding up must scale exactly."""
    poses, R, t = [], np.eye(3), np.zeros(3)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    for _ in range(steps):
        poses.append(np.hstack([R, t[:, None]]))
        t = t + R @ np.array([0.0, -climb * step_m, step_m])
        R = R @ Ry
    return np.array(poses)


def test_factor_one_and_integer_factors_return_the_original_poses():
    poses = drive(steps=41)
    np.testing.assert_allclose(faster(poses, 1.0), poses, rtol=0, atol=0)
    np.testing.assert_allclose(faster(poses, 2.0), poses[::2], rtol=0, atol=0)
    np.testing.assert_allclose(faster(poses, 3.0), poses[::3], rtol=0, atol=0)   # 0, 3, ... 39


def test_a_steady_drive_is_scaled_step_by_step():
    poses = steady_drive(steps=101, step_m=1.4, yaw_rad=math.radians(0.1), climb=0.02)
    fast = faster(poses, 1.7)
    assert len(fast) == 59                                    # t = 0, 1.7, ... 98.6 <= 100
    steps = np.linalg.norm(np.diff(fast[:, :, 3], axis=0), axis=1)
    # chords of a 0.1 deg/frame arc: linear interpolation of the position is exact to ~1e-7 m
    np.testing.assert_allclose(steps, 1.7 * 1.4 * math.sqrt(1 + 0.02 ** 2), rtol=2e-6)
    np.testing.assert_allclose(heading_changes(fast), 1.7 * math.radians(0.1), rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(fast[-1, :, 3][1], -0.02 * 1.4 * 98.6, rtol=1e-6)   # the grade stays


def test_interpolated_rotations_are_proper_and_between_their_neighbours():
    poses = drive(steps=60)
    fast = faster(poses, 1.37)
    for R in fast[:, :, :3]:
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert abs(np.linalg.det(R) - 1.0) < 1e-12
    j = 7                                                     # t = 9.59: between poses 9 and 10
    angle = lambda a, b: math.acos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1))
    whole = angle(poses[9, :, :3], poses[10, :, :3])
    np.testing.assert_allclose(angle(poses[9, :, :3], fast[j, :, :3]), 0.59 * whole, rtol=1e-6)
    np.testing.assert_allclose(angle(fast[j, :, :3], poses[10, :, :3]), 0.41 * whole, rtol=1e-6)


def test_the_script_writes_poses_and_refuses_bad_input(tmp_path):
    poses = drive(steps=9)
    src = tmp_path / "in.txt"
    src.write_text("".join(" ".join(f"{x:.12e}" for x in p.reshape(-1)) + "\n" for p in poses))
    out = subprocess.run([sys.executable, str(TOOL), str(src), "2"], capture_output=True, text=True, check=True).stdout
    got = np.array([[float(x) for x in ln.split()] for ln in out.splitlines()]).reshape(-1, 3, 4)
    np.testing.assert_allclose(got, poses[::2], rtol=1e-8, atol=1e-12)
    for bad in ("0", "-1", "nan", "fast"):
        r = subprocess.run([sys.executable, str(TOOL), str(src), bad], capture_output=True, text=True)
        assert r.returncode == 1 and f"FACTOR: expected a number > 0, found {bad!r}" in r.stderr
    r = subprocess.run([sys.executable, str(TOOL), str(src), "9"], capture_output=True, text=True)
    assert r.returncode == 1 and "expected at least 2 poses after speeding 9 poses up 9.0x, found 1" in r.stderr
    src.write_text("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0\n")
    r = subprocess.run([sys.executable, str(TOOL), str(src), "1.5"], capture_output=True, text=True)
    assert r.returncode == 1 and f"{src}: line 2: expected 12 numbers (a 3x4 pose), found 4 fields" in r.stderr
