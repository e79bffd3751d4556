#!/usr/bin/env python3
"""The README's results table (markdown) from the `fusion eval --json` files of
tools/evaluate_shipped.sh.

    results_table.py OUT MODEL [MODEL ...]     reads OUT/eval_<MODEL>.json and OUT/<MODEL>/<seq>/summary.json

Rows per test sequence (01, 07, 10, then pooled): each model, the 2D oracle of the same ground
truth, and the paper's figures (spec §9; real KITTI, for scale only). Columns: official t_rel /
r_rel, planar t_rel / r_rel, σ_r, σ_t, and the median push latency of `fusion run`."""
import json
import os
import sys

LABELS = {"fusion": "CNN-Fusion (shipped)", "fusion_bf16": "CNN-Fusion, bf16", "laser": "CNN-Laser (shipped)",
          "camera": "CNN-Cam (shipped)", "icp": "ICP baseline (point-to-line)"}
# spec §9: t_rel %, r_rel deg/100 m (CNN-Fusion); sigma_r deg / sigma_t m per model.
PAPER_DRIFT = {"07": (2.03, 0.85), "10": (7.60, 2.80)}
PAPER_SIGMA = {"01": {"camera": (0.09, 0.30), "laser": (0.30, 0.33), "fusion": (0.06, 0.30)},
               "07": {"camera": (0.06, 0.06), "laser": (0.06, 0.03), "fusion": (0.04, 0.03)},
               "10": {"camera": (0.06, 0.11), "laser": (0.08, 0.04), "fusion": (0.05, 0.04)}}


def fail(msg: str) -> None:
    print(f"results_table.py: {msg}", file=sys.stderr)
    sys.exit(2)


def load(path: str) -> dict:
    if not os.path.isfile(path):
        fail(f"{path}: expected a JSON file of tools/evaluate_shipped.sh, found nothing")
    with open(path) as fh:
        try:
            return json.load(fh)
        except json.JSONDecodeError as e:
            fail(f"{path}: expected JSON, found a parse error at line {e.lineno}: {e.msg}")


def seq_name(entry: dict) -> str:
    return os.path.basename(entry["ground_truth"]).split(".")[0]


def main() -> None:
    if len(sys.argv) < 3:
        fail("usage: results_table.py OUT MODEL [MODEL ...]")
    out, models = sys.argv[1], sys.argv[2:]
    evals = {m: load(os.path.join(out, f"eval_{m}.json")) for m in models}
    print("| sequence | model | t_rel % | r_rel °/100 m | planar t_rel % / r_rel | σ_r ° | σ_t m | push ms (p50) |")
    print("|---|---|---|---|---|---|---|---|")
    seqs = [seq_name(e) for e in evals[models[0]]["sequences"]]
    for s in seqs + ["pooled"]:
        oracle = None
        for m in models:
            ev = evals[m]
            e = ev["pooled"] if s == "pooled" else next(x for x in ev["sequences"] if seq_name(x) == s)
            oracle = e["oracle_2d"]
            lat = ""
            if s != "pooled":
                summ = load(os.path.join(out, m, s, "summary.json"))
                lat = f"{summ['latency_ms']['push']['p50']:.1f}"
            o, p = e["official"], e["planar"]
            print(f"| {s} | {LABELS.get(m, m)} | {o['t_rel_percent']:.2f} | {o['r_rel_deg_per_100m']:.2f} | "
                  f"{p['t_rel_percent']:.2f} / {p['r_rel_deg_per_100m']:.2f} | {e['sigma_r_deg']:.3f} | "
                  f"{e['sigma_t_m']:.3f} | {lat} |")
        print(f"| {s} | 2D oracle (ground truth Δd, Δθ) | {oracle['t_rel_percent']:.2f} | "
              f"{oracle['r_rel_deg_per_100m']:.2f} | 0 / 0 | 0 | 0 | |")
        if s in PAPER_DRIFT or s in PAPER_SIGMA:
            drift = PAPER_DRIFT.get(s)
            sig = PAPER_SIGMA.get(s, {})
            sig_text = "; ".join(f"{k} {v[0]:.2f} / {v[1]:.2f}" for k, v in sig.items())
            dtext = f"{drift[0]:.2f} | {drift[1]:.2f}" if drift else "– | –"
            print(f"| {s} | paper, real KITTI (σ_r / σ_t: {sig_text}) | {dtext} | – | – | – | 100 (2-core i5) |")


if __name__ == "__main__":
    main()
