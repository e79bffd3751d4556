"""Reading a `fusion run` output folder's frames.csv for the measurement tools (edge_report.py,
distance_bias.py, calibrate_spreads.py, damage_scans.py): a missing or unreadable file stops the
tool with a message naming it, never a traceback. Each tool checks the columns it needs.
"""
import csv
import os

from fusionpy import errors


def frame_rows(tool: str, run_dir: str):
    """(path of RUN_DIR/frames.csv, its rows as dicts); else `tool` stops naming the file."""
    path = os.path.join(run_dir, "frames.csv")
    try:
        with open(path, newline="") as fh:
            return path, list(csv.DictReader(fh))
    except OSError as e:
        errors.fail(tool, f"{path}: cannot read ({e.strerror})")
