"""tools/validation_table.py: the biases it reports from a `fusion run` frames.csv are the ones
integration turns into drift. On made-up frames with a known error: a constant heading offset shows
as the heading and straight biases, turns read 5 % short show as a turn scale of 0.95, slow frames
read long show as the slow bias and nowhere else, and a frames
file without the columns it needs stops it with an error naming the file and the columns.
Run: /usr/bin/python3 -m pytest tests/python
"""
import csv
import math

import pytest

import validation_table

COLUMNS = ("frame", "delta_d", "delta_theta", "delta_d_gt", "delta_theta_gt")


def write_frames(path, rows) -> str:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for i, (d_est, th_est_deg, d_gt, th_gt_deg) in enumerate(rows):
            w.writerow([i + 1, d_est, math.radians(th_est_deg), d_gt, math.radians(th_gt_deg)])
    return str(path)


def test_turns_read_short_give_the_turn_scale(tmp_path):
    # Straight frames read exactly; turning frames (both signs, |Δθ| 1.5-4.5°) read 5 % short.
    rows = [(1.0, 0.0, 1.0, 0.0)] * 20
    rows += [(0.5, 0.95 * g, 0.5, g) for g in (1.5, -2.0, 3.0, -4.5, 2.5)]
    b = validation_table.biases(write_frames(tmp_path / "frames.csv", rows))
    assert b["turn"] == pytest.approx(0.95)
    assert b["straight"] == pytest.approx(0.0)
    assert b["scale"] == pytest.approx(1.0)


def test_a_heading_offset_is_a_bias_not_a_turn_scale(tmp_path):
    # +20 millidegrees on every frame: heading and straight biases of +20; the turns of ±2° cancel
    # in the turn scale (one read 1 % long, the other 1 % short).
    rows = [(1.0, 0.02, 1.0, 0.0)] * 10 + [(0.8, 2.02, 0.8, 2.0), (0.8, -1.98, 0.8, -2.0)]
    b = validation_table.biases(write_frames(tmp_path / "frames.csv", rows))
    assert b["heading"] == pytest.approx(20.0)
    assert b["straight"] == pytest.approx(20.0)
    assert b["turn"] == pytest.approx(1.0)
    assert b["scale"] == pytest.approx(1.0)


def test_slow_frames_read_long_give_the_slow_bias(tmp_path):
    # Frames of 0.1 and 0.4 m read 60 mm long, a stop (0.01 m) and a fast frame (1.2 m) exactly:
    # the slow bias is +60 mm; the stop and the fast frame, outside 0.05-0.5 m, do not enter it.
    rows = [(0.16, 0.0, 0.1, 0.0), (0.46, 0.0, 0.4, 0.0), (0.01, 0.0, 0.01, 0.0), (1.2, 0.0, 1.2, 0.0)]
    b = validation_table.biases(write_frames(tmp_path / "frames.csv", rows))
    assert b["slow"] == pytest.approx(60.0)
    assert b["scale"] == pytest.approx((0.16 + 0.46 + 0.01 + 1.2) / (0.1 + 0.4 + 0.01 + 1.2))
    fast = validation_table.biases(write_frames(tmp_path / "fast.csv", [(1.3, 0.0, 1.2, 0.0)]))
    assert math.isnan(fast["slow"])


def test_no_turning_frame_gives_nan_not_a_division_error(tmp_path):
    b = validation_table.biases(write_frames(tmp_path / "frames.csv", [(1.0, 0.1, 1.0, 0.05)] * 5))
    assert math.isnan(b["turn"])


def test_missing_columns_name_the_file(tmp_path, capsys):
    path = tmp_path / "frames.csv"
    path.write_text("frame,delta_d\n1,1.0\n")
    with pytest.raises(SystemExit):
        validation_table.biases(str(path))
    err = capsys.readouterr().err
    assert str(path) in err and "delta_theta" in err
