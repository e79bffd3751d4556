"""Reading and writing a KITTI poses file: one 3x4 pose a line (12 numbers, row-major [R | t], camera
axes: x right, y down, z forward), as the tools that cut, mirror, speed up and reshape trajectories
need it.

Standard library only (the python3 first on PATH has no numpy).
"""
import math
import sys
from typing import Iterable, List, Sequence, TextIO, Tuple

from fusionpy import errors


def read_poses(tool: str, path: str) -> Tuple[List[str], List[List[float]]]:
    """The non-empty lines of `path` and their 12 numbers each; a bad line stops `tool` with an
    error that names the file, the line, what was expected and what was found."""
    try:
        with open(path) as fh:
            lines = [ln for ln in fh.read().splitlines() if ln.strip()]
    except OSError as e:
        errors.fail(tool, f"{path}: cannot read: {e.strerror}")
    if not lines:
        errors.fail(tool, f"{path}: expected one 3x4 pose a line, found an empty file")
    poses = []
    for i, ln in enumerate(lines, 1):
        fields = ln.split()
        if len(fields) != 12:
            errors.fail(tool, f"{path}: line {i}: expected 12 numbers (a 3x4 pose), found {len(fields)} fields")
        try:
            v = [float(f) for f in fields]
        except ValueError:
            errors.fail(tool, f"{path}: line {i}: expected 12 numbers, found {ln.strip()[:60]!r}")
        if not all(math.isfinite(x) for x in v):
            errors.fail(tool, f"{path}: line {i}: expected finite numbers, found {ln.strip()[:60]!r}")
        poses.append(v)
    return lines, poses


def write_poses(poses: Iterable[Sequence[float]], out: TextIO = sys.stdout) -> None:
    """One pose a line, its 12 numbers in %.9e (what `fusion sim --poses` and `fusion eval` read)."""
    for v in poses:
        out.write(" ".join(f"{x:.9e}" for x in v) + "\n")
