"""tools/fusionpy/kitti_poses.py: what write_poses writes, read_poses reads back to the digit printed,
and a poses file with a bad line stops the tool with an error that names the file and the line.
Run: /usr/bin/python3 -m pytest tests/python
"""
import io

import pytest

from fusionpy import kitti_poses


def test_written_poses_read_back(tmp_path):
    poses = [[1.0, 0.0, 0.0, 12.345678901, 0.0, 1.0, 0.0, -1.5e-7, 0.0, 0.0, 1.0, 1e4],
             [0.6, 0.0, -0.8, -3.0, 0.0, 1.0, 0.0, 0.25, 0.8, 0.0, 0.6, 7.0]]
    out = io.StringIO()
    kitti_poses.write_poses(poses, out)
    text = out.getvalue()
    assert text.count("\n") == 2 and all(len(line.split()) == 12 for line in text.splitlines())
    path = tmp_path / "poses.txt"
    path.write_text(text)
    lines, back = kitti_poses.read_poses("test", str(path))
    assert lines == text.splitlines()
    for a, b in zip(poses, back):
        assert b == pytest.approx(a, rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("content, found", [
    ("1 2 3\n", "line 1: expected 12 numbers (a 3x4 pose), found 3 fields"),
    (" ".join(["1"] * 12) + "\n" + " ".join(["1"] * 11 + ["x"]) + "\n", "line 2: expected 12 numbers, found"),
    (" ".join(["1"] * 11 + ["nan"]) + "\n", "line 1: expected finite numbers"),
    ("\n\n", "found an empty file"),
])
def test_a_bad_poses_file_names_file_and_line(tmp_path, content, found):
    path = tmp_path / "bad.txt"
    path.write_text(content)
    with pytest.raises(SystemExit) as stop:
        kitti_poses.read_poses("test", str(path))
    msg = str(stop.value.code)
    assert msg.startswith(f"test: {path}: ") and found in msg
