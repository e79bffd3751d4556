#!/usr/bin/env python3
"""The README's results table (markdown) from the `fusion eval --json` files of
tools/evaluate_shipped.sh.

    results_table.py OUT WORLDS MODEL [MODEL ...]   reads OUT/eval_<MODEL>_w<W>.json (W < WORLDS) and
                                                    OUT/<MODEL>/<seq>-w<W>/summary.json

Rows per test sequence (01, 07, 10, then pooled over the three): each model, the 2D oracle of the same
ground truth, and the paper's figures (docs/spec.md §9; real KITTI, for scale only). Every figure is the mean
over the test worlds with its spread (min-max) when there are several: "2.41 (2.10-2.72)". Columns:
official t_rel / r_rel, planar t_rel, σ_r, σ_t, and the median push latency of `fusion run`."""
import os
import sys

from fusionpy import errors, json_file

LABELS = {"fusion": "CNN-Fusion + ICP refinement (shipped)", "fusion_unrefined": "CNN-Fusion alone (--refine none)",
          "fusion_bf16": "CNN-Fusion + ICP, bf16", "fusion_int8": "CNN-Fusion + ICP, int8",
          "laser": "CNN-Laser + ICP refinement (shipped)", "laser_unrefined": "CNN-Laser alone (--refine none)",
          "camera": "CNN-Cam (shipped)", "icp": "ICP baseline (point-to-line)"}
# docs/spec.md §9: t_rel %, r_rel deg/100 m (CNN-Fusion); sigma_r deg / sigma_t m per model.
PAPER_DRIFT = {"07": (2.03, 0.85), "10": (7.60, 2.80)}
PAPER_SIGMA = {"01": {"camera": (0.09, 0.30), "laser": (0.30, 0.33), "fusion": (0.06, 0.30)},
               "07": {"camera": (0.06, 0.06), "laser": (0.06, 0.03), "fusion": (0.04, 0.03)},
               "10": {"camera": (0.06, 0.11), "laser": (0.08, 0.04), "fusion": (0.05, 0.04)}}


def fail(msg: str) -> None:
    errors.fail("results_table.py", msg, status=2)


def load(path: str) -> dict:
    return json_file.load("results_table.py", path, "tools/evaluate_shipped.sh", status=2)


def seq_name(entry: dict) -> str:
    return os.path.basename(entry["ground_truth"]).split(".")[0]


def spread(values, digits: int) -> str:
    """mean (min-max) over the worlds; the mean alone for one world."""
    mean = sum(values) / len(values)
    if len(values) == 1:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ({min(values):.{digits}f}–{max(values):.{digits}f})"


def entry(ev: dict, s: str) -> dict:
    return ev["pooled"] if s == "pooled" else next(x for x in ev["sequences"] if seq_name(x) == s)


def main() -> None:
    if len(sys.argv) < 4 or not sys.argv[2].isdigit() or int(sys.argv[2]) < 1:
        fail("usage: results_table.py OUT WORLDS MODEL [MODEL ...]   (WORLDS: a count >= 1)")
    out, worlds, models = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    evals = {m: [load(os.path.join(out, f"eval_{m}_w{k}.json")) for k in range(worlds)] for m in models}
    print("| sequence | model | t_rel % | r_rel °/100 m | planar t_rel % | σ_r ° | σ_t m | push ms (p50) |")
    print("|---|---|---|---|---|---|---|---|")
    seqs = [seq_name(e) for e in evals[models[0]][0]["sequences"]]
    for s in seqs + ["pooled"]:
        oracle = []
        for m in models:
            es = [entry(ev, s) for ev in evals[m]]
            oracle = [e["oracle_2d"] for e in es]
            lat = ""
            if s != "pooled":
                p50 = [load(os.path.join(out, m, f"{s}-w{k}", "summary.json"))["latency_ms"]["push"]["p50"]
                       for k in range(worlds)]
                lat = f"{sum(p50) / len(p50):.1f}"
            col = lambda f, d: spread([f(e) for e in es], d)  # noqa: E731
            print(f"| {s} | {LABELS.get(m, m)} | {col(lambda e: e['official']['t_rel_percent'], 2)} | "
                  f"{col(lambda e: e['official']['r_rel_deg_per_100m'], 2)} | "
                  f"{col(lambda e: e['planar']['t_rel_percent'], 2)} | {col(lambda e: e['sigma_r_deg'], 3)} | "
                  f"{col(lambda e: e['sigma_t_m'], 3)} | {lat} |")
        print(f"| {s} | 2D oracle (ground truth Δd, Δθ) | {spread([o['t_rel_percent'] for o in oracle], 2)} | "
              f"{spread([o['r_rel_deg_per_100m'] for o in oracle], 2)} | 0 | 0 | 0 | |")
        if s in PAPER_DRIFT or s in PAPER_SIGMA:
            drift = PAPER_DRIFT.get(s)
            sig = PAPER_SIGMA.get(s, {})
            sig_text = "; ".join(f"{k} {v[0]:.2f} / {v[1]:.2f}" for k, v in sig.items())
            dtext = f"{drift[0]:.2f} | {drift[1]:.2f}" if drift else "– | –"
            print(f"| {s} | paper, real KITTI (σ_r / σ_t: {sig_text}) | {dtext} | – | – | – | 100 (2-core i5) |")


if __name__ == "__main__":
    main()
