"""tools/flatten_trajectory.py: a trajectory laid flat keeps its path on the map and its headings,
loses its elevation, pitch and roll, and stays a proper rotation; a bad poses file stops it with an
error that names the file.
Run: /usr/bin/python3 -m pytest tests/python
"""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

import flatten_trajectory
from test_mirror_trajectory import drive

TOOL = Path(__file__).resolve().parents[2] / "tools" / "flatten_trajectory.py"


def flattened(poses: np.ndarray) -> np.ndarray:
    return np.array([np.array(flatten_trajectory.flatten_pose(list(p.reshape(-1)))).reshape(3, 4) for p in poses])


def climbing_drive() -> np.ndarray:
    """drive() with a 4 % grade added: its heights change by several metres."""
    poses = drive(80, seed=5)
    for i, p in enumerate(poses):
        p[1, 3] -= 0.04 * np.hypot(p[0, 3], p[2, 3])   # camera y is down: up the hill
        p[1, 3] -= 0.5 * math.sin(i / 9.0)
    return poses


def test_flat_keeps_the_map_path_and_headings_and_drops_the_rest():
    poses = climbing_drive()
    flat = flattened(poses)
    assert np.ptp(poses[:, 1, 3]) > 2.0                               # the input climbs
    np.testing.assert_allclose(flat[:, 1, 3], 0.0, atol=1e-12)        # no elevation left
    np.testing.assert_allclose(flat[:, [0, 2], 3], poses[:, [0, 2], 3], atol=1e-12)   # the path on the map
    for p, f in zip(poses, flat):
        R = f[:, :3]
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert abs(np.linalg.det(R) - 1.0) < 1e-12
        np.testing.assert_allclose(R[:, 1], [0.0, 1.0, 0.0], atol=1e-12)   # no pitch, no roll
        # the forward axis points where the original's does on the map
        fwd = p[:, 2]
        assert abs(math.atan2(R[0, 2], R[2, 2]) - math.atan2(fwd[0], fwd[2])) < 1e-12


def test_bad_file_is_named(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("1 0 0\n")
    r = subprocess.run([sys.executable, str(TOOL), str(bad)], capture_output=True, text=True,
                       env={"PYTHONPATH": str(TOOL.parent)})
    assert r.returncode != 0 and "bad.txt" in r.stderr, r.stderr
