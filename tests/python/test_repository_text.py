"""The tracked text speaks of the product alone: no path outside the repository (the sibling
folder of shared notes, a development machine's work folder), no development diary (numbered
sessions, stages or issues), and a README short enough to read. Skipped outside a git checkout (a source tarball has no `git ls-files`)."""
import os
import re
import subprocess

import pytest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
README_LIMIT = 12 * 1024
FORBIDDEN = [
    (re.compile(r"\.\./shared"), "a path outside the repository"),
    (re.compile(r"(?<![\w.])/work/"), "a path of the development machine"),
    (re.compile(r"\bsessions?\s+\d+|\b(earlier|later|previous|this|next) session\b", re.I), "a session diary"),
    (re.compile(r"\bstages?\s+\d+[a-z]?\b", re.I), "a stage diary"),
    (re.compile(r"\bissues?\s+#?\d+\b", re.I), "an issue diary"),
]
# This file names the patterns it forbids.
SELF = os.path.relpath(__file__, REPO)


def tracked_text_files():
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    for path in out.decode().split("\0"):
        if not path or path == SELF or not os.path.isfile(os.path.join(REPO, path)):
            continue
        with open(os.path.join(REPO, path), "rb") as fh:
            data = fh.read()
        if b"\0" in data[:8192]:
            continue                                   # binary: weight files, images, golden frames
        yield path, data.decode("utf-8", errors="replace")


def test_no_outside_path_and_no_diary():
    found = []
    for path, text in tracked_text_files():
        for n, line in enumerate(text.splitlines(), start=1):
            for pattern, what in FORBIDDEN:
                if pattern.search(line):
                    found.append(f"{path}:{n}: {what}: {line.strip()[:120]}")
    assert not found, "\n".join(found[:40]) + (f"\n... and {len(found) - 40} more" if len(found) > 40 else "")


def test_readme_is_short():
    size = os.path.getsize(os.path.join(REPO, "README.md"))
    assert size <= README_LIMIT, f"README.md: expected at most {README_LIMIT} bytes, found {size}"
