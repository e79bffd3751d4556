"""The include chain of the C++ libraries (src/CMakeLists.txt): a file may include headers of its
own layer and of the layers below, never above.

    kernels  <  model  <  odometer  <  data  <  sim        (tools/ bench/ tests/ fuzz/ examples/: any)

A file's layer is its folder under include/fusion/ or src/; a public header at the top of
include/fusion/ has the layer TOP_LEVEL gives it (odometer.hpp, the embedding API: odometer; isa.hpp,
the kernel-path enum the API names without the kernel headers: kernels). Every
`#include "fusion/LAYER/..."` and `#include "fusion/NAME.hpp"` is checked; a file of an unknown
folder, an unknown top-level header, or an include of either, is an error too (a new folder or
top-level header needs a place in the chain).

    python3 tools/check_layers.py [ROOT]     exit 0, or 1 listing each "FILE:LINE: ..." (standard library only)
"""
import os
import re
import sys

CHAIN = ("kernels", "model", "odometer", "data", "sim")
RANK = {name: i for i, name in enumerate(CHAIN)}
TOP_LEVEL = {"odometer.hpp": "odometer", "isa.hpp": "kernels"}
INCLUDE = re.compile(r'^\s*#\s*include\s+"fusion/([A-Za-z_0-9]+)(/|\.hpp")')


def layer_of(rel: str):
    """include/fusion/LAYER/... or src/LAYER/... -> LAYER; include/fusion/NAME.hpp -> TOP_LEVEL[NAME.hpp]."""
    parts = rel.split("/")
    if parts[:2] == ["include", "fusion"]:
        return TOP_LEVEL.get(parts[2], parts[2]) if len(parts) == 3 else parts[2]
    return parts[1]


def check(root: str):
    problems, files = [], 0
    for top in ("include/fusion", "src"):
        for dirpath, _, names in os.walk(os.path.join(root, top)):
            for name in sorted(names):
                if not name.endswith((".hpp", ".cpp", ".def")):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, root).replace(os.sep, "/")
                own = layer_of(rel)
                files += 1
                if own not in RANK and rel.count("/") == 2 and rel.startswith("include/fusion/"):
                    problems.append(f"{rel}: top-level header: expected one of {', '.join(sorted(TOP_LEVEL))} "
                                    f"(TOP_LEVEL gives their layers), found another")
                    continue
                if own not in RANK:
                    problems.append(f"{rel}: folder '{own}': expected one of the chain {' < '.join(CHAIN)}, "
                                    f"found a folder outside it")
                    continue
                with open(path, encoding="utf-8", errors="replace") as fh:
                    for number, line in enumerate(fh, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        top = m.group(2) == '.hpp"'
                        target = TOP_LEVEL.get(m.group(1) + ".hpp", "") if top else m.group(1)
                        if top and target not in RANK:
                            problems.append(f"{rel}:{number}: include of 'fusion/{m.group(1)}.hpp': expected a "
                                            f"top-level header of {', '.join(sorted(TOP_LEVEL))}, found an unknown one")
                        elif target not in RANK:
                            problems.append(f"{rel}:{number}: include of 'fusion/{m.group(1)}': expected a layer "
                                            f"of {' < '.join(CHAIN)}, found an unknown one")
                        elif RANK[target] > RANK[own]:
                            problems.append(f"{rel}:{number}: the {own} layer includes {line.strip()[9:]}: expected "
                                            f"headers of {own} or below ({' < '.join(CHAIN[:RANK[own] + 1])}), "
                                            f"found the {target} layer above it")
    return problems, files


def main() -> int:
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))
    problems, files = check(root)
    if files == 0:
        print(f"check_layers: {root}: expected include/fusion and src, found no C++ files", file=sys.stderr)
        return 1
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        print(f"check_layers: {len(problems)} include(s) against the chain {' < '.join(CHAIN)}", file=sys.stderr)
        return 1
    print(f"check_layers: {files} files, every include follows {' < '.join(CHAIN)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
