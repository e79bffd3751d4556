"""The paper-head file inside an extended one: the inverse of tools/extend_heads.py's merge.

    /usr/bin/python3 tools/paper_heads.py EXTENDED.fwt OUT.fwt [--heads paper]

An extended file (tools/extend_heads.py, then tools/export_weights.py) holds its paper-head file
whole: its heads' first hidden units are the file's, and the file's thresholds read only them,

    hidden  = [relu(fc1 f) ; relu(fc1_ext f)]          H + H_ext units
    logit_j = fc2_j · hidden[:H]                        the file's thresholds (their other columns 0)

so the paper-head network is fc1's first H rows, and fc2's rows of the paper thresholds, first H
columns; every other tensor, the int8 calibration and the network sizes are the same. H is read
from the file: the paper thresholds' columns of fc2 are zero from H on (in both heads, the same H),
which is checked, so a file that is not such an extension is refused, naming the tensor. The
translation prior is the paper classes' slice of the extended one, normalised again (the merge
carried the file's prior into the wide classes and normalised it). The output has the paper
heads (--heads, train.py's head_bins): what docs/results.md's paper-head figures run, without the
hours of training to their checkpoints. Golden frames are not carried: `fusion golden` needs the
extended file's own.
"""
import argparse
import sys
import types

import numpy as np

import check_weight_file as cwf
import export_weights
import import_weights
import train
from fusionpy import errors, weight_layout

TOOL = "paper_heads"


def fail(msg: str) -> None:
    errors.fail(TOOL, msg)


def hidden_of_paper(fc2: np.ndarray, rows: slice, where: str) -> int:
    """H: one past the last column of fc2 that the paper thresholds' rows read."""
    used = np.flatnonzero(np.any(fc2[rows] != 0, axis=0))
    h = int(used[-1]) + 1 if used.size else 0
    if h == 0 or h == fc2.shape[1]:
        fail(f"{where}: expected the paper thresholds to read only the first hidden units (an extension "
             f"by tools/extend_heads.py), found them reading {'none' if h == 0 else 'all ' + str(h)}")
    return h


def file_dtypes(path: str, count: int) -> dict:
    """Each tensor's dtype in the file (the table's dtype codes; the file was checked by read_file)."""
    with open(path, "rb") as fh:
        data = fh.read()
    out = {}
    for i in range(count):
        off = cwf.HEADER_BYTES + cwf.ENTRY_BYTES * i
        raw = weight_layout.unpack(data, cwf.ENTRY["name"], off)
        out[raw[:raw.find(b"\0")].decode("ascii")] = cwf.DTYPES[weight_layout.unpack(data, cwf.ENTRY["dtype"], off)][1]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", help="the extended weight file (.fwt)")
    ap.add_argument("out", help="the paper-head weight file to write")
    ap.add_argument("--heads", default="paper", help="train.py's head bins of the file inside (default paper)")
    a = ap.parse_args(argv)
    try:
        bins = train.head_bins(a.heads)
    except ValueError as e:
        fail(f"--heads: {e}")
    h, t = import_weights.read_file(a.file)
    dtypes = file_dtypes(a.file, h["tensor_count"])
    offsets, hidden = {}, {}
    for head in ("rotation", "translation"):
        lo, width, k = bins[f"{head}_lo"], bins[f"{head}_width"], bins[f"{head}_classes"]
        wk = int(h[f"{head}_classes"])
        if wk <= k:
            fail(f"{a.file}: {head}_classes: expected more than the {a.heads} heads' {k} (an extended file), found {wk}")
        offsets[head] = import_weights.threshold_offset(lo, width, k, float(h[f"{head}_lo"]), float(h[f"{head}_width"]),
                                                        wk, f"{a.file}: {head} head")
        name = f"head_{head}.fc2.weight"
        hidden[head] = hidden_of_paper(np.asarray(t[name], np.float64), slice(offsets[head], offsets[head] + k - 1),
                                       f"{a.file}: {name}")
    if hidden["rotation"] != hidden["translation"]:
        fail(f"{a.file}: head_hidden: expected both heads' paper thresholds to read the same first units, found "
             f"{hidden['rotation']} (rotation) and {hidden['translation']} (translation)")
    n = hidden["rotation"]
    tensors = []
    for name, v in t.items():
        head = name.split(".")[0].removeprefix("head_")
        if head in offsets:
            k = bins[f"{head}_classes"]
            rows = slice(offsets[head], offsets[head] + k - 1)
            if name.endswith("fc1.weight") or name.endswith("fc1.bias"):
                v = v[:n]
            elif name.endswith("fc2.weight"):
                v = v[rows, :n]
            elif name.endswith("fc2.bias"):
                v = v[rows]
            elif name == export_weights.LOG_PRIOR:
                lp = np.asarray(v, np.float64)[offsets[head]:offsets[head] + k]
                lp = lp - np.log(np.exp(lp - lp.max()).sum()) - lp.max()
                v = lp
        tensors.append((name, np.ascontiguousarray(v, dtype=dtypes[name])))
    kind = h["kind"]
    cfg = types.SimpleNamespace(**({k: h[k] for k in h if not k.endswith("_convs")} | bins | {"head_hidden": n}))
    if kind in ("fusion", "laser"):
        cfg.laser_convs = h["laser_convs"][:h["laser_conv_count"]]
    if kind in ("fusion", "camera"):
        cfg.camera_convs = h["camera_convs"][:h["camera_conv_count"]]
    ranges = h.get("camera_activation_ranges") if kind in ("fusion", "camera") else None
    if ranges is not None and not np.any(np.asarray(ranges)):
        ranges = None   # not calibrated: zeros, as the exporter writes them
    data = export_weights.build_file(cfg, kind, tensors, ranges)
    try:
        with open(a.out, "wb") as fh:
            fh.write(data)
    except OSError as e:
        fail(f"{a.out}: cannot write: {e.strerror}")
    print(f"{a.out}: {kind} model with the {a.heads} heads ({bins['translation_classes']} / {bins['rotation_classes']} "
          f"classes, head_hidden {n}) from {a.file} (head_hidden {h['head_hidden']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
