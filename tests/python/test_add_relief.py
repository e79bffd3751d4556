"""tools/add_relief.py: a trajectory given a relief keeps its path on the map and its headings,
climbs and descends within the grade asked for, pitches the car with the road (its forward axis
along the 3D step), stays a proper rotation and is deterministic in its seed; bad arguments are
refused naming them.
Run: /usr/bin/python3 -m pytest tests/python
"""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

import add_relief
from test_mirror_trajectory import drive

TOOL = Path(__file__).resolve().parents[2] / "tools" / "add_relief.py"


def as_array(poses) -> np.ndarray:
    return np.array([np.array(p).reshape(3, 4) for p in poses])


def straight_drive(frames: int = 600, step: float = 3.5) -> list:
    """A straight highway at `step` m a frame, along the camera's z axis."""
    return [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, step * i] for i in range(frames)]


def test_relief_keeps_the_map_path_and_pitches_with_the_road():
    src = straight_drive()
    hilly = as_array(add_relief.add_relief(src, seed=4, max_grade=0.05))
    flat = as_array(src)
    np.testing.assert_allclose(hilly[:, [0, 2], 3], flat[:, [0, 2], 3], atol=1e-9)    # the path on the map
    heights = -hilly[:, 1, 3]
    assert heights[0] == 0.0 and np.ptp(heights) > 5.0                                 # 2 km of road climbs
    grades = np.diff(heights) / 3.5
    assert np.abs(grades).max() <= 0.05 + 1e-3
    for p, q in zip(hilly, hilly[1:]):
        R = p[:, :3]
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert abs(np.linalg.det(R) - 1.0) < 1e-12
        step = q[:, 3] - p[:, 3]
        cos = step @ R[:, 2] / np.linalg.norm(step)
        assert cos > math.cos(math.radians(0.1))                                       # pitched with the road


def test_relief_keeps_headings_of_a_winding_drive_and_is_deterministic():
    src = [list(p.reshape(-1)) for p in drive(80, seed=7)]
    a = as_array(add_relief.add_relief(src, seed=9, max_grade=0.04))
    b = as_array(add_relief.add_relief(src, seed=9, max_grade=0.04))
    c = as_array(add_relief.add_relief(src, seed=10, max_grade=0.04))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a[:, 1, 3], c[:, 1, 3])
    yaw = lambda R: math.atan2(R[0, 2], R[2, 2])
    for p, q in zip(as_array(src), a):
        assert abs(yaw(p[:, :3]) - yaw(q[:, :3])) < 1e-9


def test_bad_grade_and_file_are_named(tmp_path):
    poses = tmp_path / "p.txt"
    poses.write_text("".join(" ".join(str(x) for x in v) + "\n" for v in straight_drive(5)))
    run = lambda *a: subprocess.run([sys.executable, str(TOOL), *map(str, a)], capture_output=True, text=True,
                                    env={"PYTHONPATH": str(TOOL.parent)})
    r = run(poses, "--seed", 1, "--max-grade", "0.5")
    assert r.returncode != 0 and "--max-grade" in r.stderr
    bad = tmp_path / "bad.txt"
    bad.write_text("1 0\n")
    r = run(bad, "--seed", 1)
    assert r.returncode != 0 and "bad.txt" in r.stderr
    r = run(poses, "--seed", 1)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 5
