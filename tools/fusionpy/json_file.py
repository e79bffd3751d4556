"""Reading and writing the JSON files one tool writes for another (`fusion eval --json`, `fusion
run`'s summary.json, the measurement tools' reports): a missing file, a parse error or a failed
write stops the tool with a message that names the file (and, reading, the tool expected to have
written it), never a traceback.
"""
import json
import os

from fusionpy import errors


def load(tool: str, path: str, writer: str, status: int = 1) -> dict:
    """The JSON object in `path`, which `writer` should have written; else `tool` stops (status)."""
    if not os.path.isfile(path):
        errors.fail(tool, f"{path}: expected a JSON file of {writer}, found nothing", status)
    with open(path) as fh:
        try:
            return json.load(fh)
        except json.JSONDecodeError as e:
            errors.fail(tool, f"{path}: expected JSON, found a parse error at line {e.lineno}: {e.msg}", status)


def save(tool: str, path: str, value, status: int = 1) -> None:
    """`value` as indented JSON with a final newline in `path`; else `tool` stops (status)."""
    try:
        with open(path, "w") as fh:
            json.dump(value, fh, indent=2)
            fh.write("\n")
    except OSError as e:
        errors.fail(tool, f"{path}: cannot write ({e.strerror})", status)
