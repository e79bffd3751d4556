"""tools/mirror_trajectory.py: the left-right mirror image of a KITTI trajectory keeps every step's
length, negates every heading change, stays a proper rotation, and is its own inverse; a bad poses
file stops it with an error that names the file and the line.
Run: /usr/bin/python3 -m pytest tests/python
"""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

import mirror_trajectory

TOOL = Path(__file__).resolve().parents[2] / "tools" / "mirror_trajectory.py"


def drive(steps: int = 60, seed: int = 3) -> np.ndarray:
    """A 3D drive: heading (about y, down), some pitch and roll, forward steps of 0.3-2.5 m."""
    rng = np.random.default_rng(seed)
    poses, R, t = [], np.eye(3), np.zeros(3)
    for _ in range(steps):
        poses.append(np.hstack([R, t[:, None]]))
        yaw, pitch, roll = rng.normal(0, 0.03), rng.normal(0, 0.002), rng.normal(0, 0.002)
        cy, sy, cp, sp, cr, sr = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
        Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        Rx = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
        Rz = np.array([[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]])
        step = R @ np.array([rng.normal(0, 0.05), rng.normal(0, 0.01), rng.uniform(0.3, 2.5)])
        R, t = R @ Ry @ Rx @ Rz, t + step
    return np.array(poses)


def mirrored(poses: np.ndarray) -> np.ndarray:
    return np.array([np.array(mirror_trajectory.mirror_pose(list(p.reshape(-1)))).reshape(3, 4) for p in poses])


def heading_changes(poses: np.ndarray) -> np.ndarray:
    """Yaw of each relative step R_i^T R_{i+1} about the camera's y axis."""
    rel = [a[:, :3].T @ b[:, :3] for a, b in zip(poses, poses[1:])]
    return np.array([math.atan2(r[0, 2], r[0, 0]) for r in rel])


def test_steps_keep_their_length_and_turns_change_side():
    poses = drive()
    mirror = mirrored(poses)
    steps = np.linalg.norm(np.diff(poses[:, :, 3], axis=0), axis=1)
    np.testing.assert_allclose(np.linalg.norm(np.diff(mirror[:, :, 3], axis=0), axis=1), steps, rtol=0, atol=1e-12)
    turns = heading_changes(poses)
    assert np.abs(turns).max() > 0.05                    # the drive does turn
    np.testing.assert_allclose(heading_changes(mirror), -turns, rtol=0, atol=1e-12)


def test_the_mirror_is_a_proper_rotation_and_its_own_inverse():
    poses = drive()
    mirror = mirrored(poses)
    for R in mirror[:, :, :3]:
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert abs(np.linalg.det(R) - 1.0) < 1e-12
    np.testing.assert_allclose(mirrored(mirror), poses, rtol=0, atol=0)
    np.testing.assert_allclose(mirror[:, 0, 3], -poses[:, 0, 3])          # x (right) changes sign
    np.testing.assert_allclose(mirror[:, 1:, 3], poses[:, 1:, 3])         # height and forward stay


def test_the_script_writes_a_file_the_readers_take(tmp_path):
    poses = drive(steps=5)
    src = tmp_path / "in.txt"
    src.write_text("".join(" ".join(f"{x:.12e}" for x in p.reshape(-1)) + "\n" for p in poses))
    out = subprocess.run([sys.executable, str(TOOL), str(src)], capture_output=True, text=True, check=True).stdout
    got = np.array([[float(x) for x in ln.split()] for ln in out.splitlines()]).reshape(-1, 3, 4)
    np.testing.assert_allclose(got, mirrored(poses), rtol=1e-8, atol=1e-12)


def test_a_bad_line_names_the_file_and_the_line(tmp_path):
    src = tmp_path / "bad.txt"
    src.write_text("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n")
    r = subprocess.run([sys.executable, str(TOOL), str(src)], capture_output=True, text=True)
    assert r.returncode == 1
    assert f"mirror_trajectory: {src}: line 2: expected 12 numbers (a 3x4 pose), found 11 fields" in r.stderr
    src.write_text("1 0 0 0 0 1 0 0 0 0 1 nan\n")
    r = subprocess.run([sys.executable, str(TOOL), str(src)], capture_output=True, text=True)
    assert r.returncode == 1 and "line 1: expected finite numbers" in r.stderr
    r = subprocess.run([sys.executable, str(TOOL), str(tmp_path / "missing.txt")], capture_output=True, text=True)
    assert r.returncode == 1 and "missing.txt: cannot read" in r.stderr
