"""The public surface stays small: `#include "fusion/odometer.hpp"` reaches no header of
include/fusion/kernels/ (the operators, the worker pool and its <pthread.h>) and at most LIMIT
lines of project headers in all, and the check is not blind: a copy of the headers with odometer.hpp
including the network again must fail, naming the kernel headers it reaches.

    python3 tests/public_surface.py CXX ROOT     exit 0, or 1 saying what odometer.hpp reaches (standard library only)

CXX is the compiler of the build (ctest `public_surface` passes CMAKE_CXX_COMPILER); only its
preprocessor runs.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

LIMIT = 700  # lines of project headers, odometer.hpp included
FORBIDDEN = "fusion/kernels/"
LINEMARKER = re.compile(r'^# \d+ "([^"]+)"')


def reached(cxx: str, include_dir: str):
    """The project headers (under include_dir/fusion) that `#include "fusion/odometer.hpp"` reaches."""
    run = subprocess.run([cxx, "-std=c++20", "-I", include_dir, "-E", "-x", "c++", "-"],
                         input='#include "fusion/odometer.hpp"\n', capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"{cxx} -E: expected the preprocessed odometer.hpp, found exit {run.returncode}:\n"
                           f"{run.stderr}")
    root = os.path.realpath(os.path.join(include_dir, "fusion"))
    found = set()
    for line in run.stdout.splitlines():
        m = LINEMARKER.match(line)
        if m:
            path = os.path.realpath(m.group(1))
            if path.startswith(root + os.sep):
                found.add(path)
    return sorted(found), root


def problems_of(cxx: str, include_dir: str):
    headers, root = reached(cxx, include_dir)
    lines = {}
    for path in headers:
        with open(path, encoding="utf-8", errors="replace") as fh:
            lines[os.path.relpath(path, os.path.dirname(root)).replace(os.sep, "/")] = sum(1 for _ in fh)
    problems = []
    kernels = [name for name in lines if name.startswith(FORBIDDEN)]
    if kernels:
        problems.append(f"odometer.hpp: expected no header of include/{FORBIDDEN}, found {len(kernels)}: "
                        + ", ".join(kernels))
    total = sum(lines.values())
    if total > LIMIT:
        problems.append(f"odometer.hpp: expected at most {LIMIT} lines of project headers, found {total} in "
                        f"{len(lines)} headers")
    return problems, lines


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    cxx, root = sys.argv[1], os.path.abspath(sys.argv[2])
    include_dir = os.path.join(root, "include")
    problems, lines = problems_of(cxx, include_dir)
    for name, count in sorted(lines.items()):
        print(f"{count:6d}  include/{name}")
    print(f"{sum(lines.values()):6d}  in {len(lines)} project headers (limit {LIMIT}; none of include/{FORBIDDEN})")
    if problems:
        for p in problems:
            print(f"FAIL: {p}", file=sys.stderr)
        return 1

    # Not blind: odometer.hpp including the network again must fail, naming a kernel header.
    with tempfile.TemporaryDirectory() as work:
        copy = os.path.join(work, "include")
        shutil.copytree(include_dir, copy)
        with open(os.path.join(copy, "fusion", "odometer.hpp"), "a", encoding="utf-8") as fh:
            fh.write('\n#include "fusion/model/network.hpp"\n')
        planted, _ = problems_of(cxx, copy)
        if not any("kernels/conv2d.hpp" in p for p in planted):
            print("FAIL: odometer.hpp including fusion/model/network.hpp passed the check", file=sys.stderr)
            return 1
        print("OK: odometer.hpp including the network again was caught:")
        for p in planted:
            print(f"  {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
