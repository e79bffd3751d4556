"""The held-out split against the acceptance criteria of the edges-of-the-domain work, from the
result file of `FUSION_EVAL_SPLIT=holdout tools/evaluate_shipped.sh` and tools/edge_report.py's
reports over its runs.

    python3 experiments/holdout_criteria.py HOLDOUT_JSON EDGES_SHIPPED_JSON [EDGES_PAPER_JSON] [--json OUT]

HOLDOUT_JSON: OUT/holdout.json (tools/collect_runs.py, one entry per world). EDGES_SHIPPED_JSON:
tools/edge_report.py over the shipped files' default and network-alone runs (OUT/fusion/*,
OUT/fusion_unrefined/*) at their heads' edges (4.0 m, 10°); EDGES_PAPER_JSON: the same two models
with the paper-head files (`FUSION_EVAL_MODELS="fusion fusion_unrefined"` into another OUT) at the
paper's edges (2.7 m, 5.6°); without it (no paper-head files at hand) those two criteria are
listed as not measured, and not met. Each criterion is checked on the means over worlds (or on the frames
pooled over them) and printed with its figures, PASS or FAIL; nothing is chosen here. Standard
library only.
"""
import argparse
import json
import os
import sys

from fusionpy import errors, json_file
from fusionpy.held_out import GROUPS, SEQUENCES

TOOL = "holdout_criteria"


def mean(values):
    return sum(values) / len(values)


def figures(models: dict, model: str, seq: str) -> dict:
    try:
        entries = models[model]["sequences"][seq]
    except KeyError:
        errors.fail(TOOL, f"models.{model}.sequences.{seq}: expected in the holdout result file, found none")
    return {k: mean([e[k] for e in entries]) for k in ("t_rel_percent", "sigma_r_deg", "sigma_t_m", "oracle_t_rel_percent")}


def pooled_edges(reports: dict, model_dir: str, names) -> dict:
    """Sums of edge_report counts over the runs OUT/<model_dir>/<name>-wW."""
    total = {"beyond": 0, "flagged_or_within": 0, "inside": 0, "inside_flagged": 0, "covered_frames": 0,
             "d_within": 0, "theta_within": 0}
    for run, r in reports.items():
        parts = os.path.normpath(run).split(os.sep)
        if parts[-2] != model_dir or parts[-1].rsplit("-w", 1)[0] not in names:
            continue
        total["beyond"] += r["beyond"]["frames"]
        total["flagged_or_within"] += r["beyond"]["flagged_or_within"]
        total["inside"] += r["inside"]["frames"]
        total["inside_flagged"] += r["inside"]["flagged"]
        c = r.get("two_spread_coverage") or {"frames": 0}
        total["covered_frames"] += c["frames"]
        total["d_within"] += c.get("delta_d_within_2_spreads", 0)
        total["theta_within"] += c.get("delta_theta_within_2_spreads", 0)
    return total


def share(n, d):
    return None if d == 0 else n / d


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("holdout")
    ap.add_argument("edges_shipped")
    ap.add_argument("edges_paper", nargs="?")
    ap.add_argument("--json")
    a = ap.parse_args()
    models = json_file.load(TOOL, a.holdout, "the holdout result file")["models"]
    shipped = json_file.load(TOOL, a.edges_shipped, "an edge_report.py report")
    paper = json_file.load(TOOL, a.edges_paper, "an edge_report.py report") if a.edges_paper else None
    checks = []

    def check(name, ok, detail):
        checks.append({"criterion": name, "pass": bool(ok), "detail": detail})

    for seq in GROUPS["highway"]:
        alone, default = figures(models, "fusion_unrefined", seq), figures(models, "fusion", seq)
        # The best scan-matching baseline: plain and gated ICP, on the layer and (when the result
        # file has them: tools/evaluate_shipped.sh since the terrain-free layer) on the terrain-free layer.
        baselines = [b for b in ("icp", "icp_gated", "icp_terrain_free", "icp_gated_terrain_free")
                     if b in models or b in ("icp", "icp_gated")]
        oracle = alone["oracle_t_rel_percent"]
        strong = min(figures(models, b, seq)["t_rel_percent"] for b in baselines)
        check(f"highway {seq}: network alone <= 2x oracle", alone["t_rel_percent"] <= 2 * oracle,
              f"{alone['t_rel_percent']:.2f} % against 2 x {oracle:.2f} %")
        check(f"highway {seq}: default <= 1.5x oracle", default["t_rel_percent"] <= 1.5 * oracle,
              f"{default['t_rel_percent']:.2f} % against 1.5 x {oracle:.2f} %")
        check(f"highway {seq}: default <= the better ICP baseline", default["t_rel_percent"] <= strong,
              f"{default['t_rel_percent']:.2f} % against {strong:.2f} %")
    for seq in GROUPS["city"]:
        alone = figures(models, "fusion_unrefined", seq)
        oracle = alone["oracle_t_rel_percent"]
        check(f"city {seq}: network alone <= 1.25x oracle", alone["t_rel_percent"] <= 1.25 * oracle,
              f"{alone['t_rel_percent']:.2f} % against 1.25 x {oracle:.2f} %")
        for single in ("laser_unrefined", "camera"):
            other = figures(models, single, seq)
            for k, unit in (("t_rel_percent", "%"), ("sigma_t_m", "m"), ("sigma_r_deg", "°")):
                check(f"city {seq}: network alone <= {single} in {k}", alone[k] <= other[k],
                      f"{alone[k]:.4g} against {other[k]:.4g} {unit}")
    for p in ("fusion_bf16", "fusion_int8"):
        if p not in models:
            continue
        for seq in models["fusion"]["sequences"]:
            f32, low = figures(models, "fusion", seq)["t_rel_percent"], figures(models, p, seq)["t_rel_percent"]
            check(f"{p} {seq}: t_rel within 1 % of fp32", abs(low - f32) <= 0.01 * f32,
                  f"{low:.3f} % against {f32:.3f} %")
    for label, reports, edges in (("shipped heads (4.0 m, 10°)", shipped, "shipped"), ("paper's heads (2.7 m, 5.6°)", paper, "paper")):
        for model_dir in ("fusion", "fusion_unrefined"):
            if reports is None:
                check(f"{model_dir}: frames beyond the {label} flagged or within 10 % >= 95 %", False,
                      "not measured: no report of the paper-head files' runs")
                continue
            t = pooled_edges(reports, model_dir, SEQUENCES)
            s = share(t["flagged_or_within"], t["beyond"])
            check(f"{model_dir}: frames beyond the {label} flagged or within 10 % >= 95 %",
                  s is None or s >= 0.95, f"{t['flagged_or_within']} of {t['beyond']}" + ("" if s is None else f" ({100 * s:.1f} %)"))
            if edges == "shipped":
                s = share(t["inside_flagged"], t["inside"])
                check(f"{model_dir}: in-range frames flagged < 1 %", s is not None and s < 0.01,
                      f"{t['inside_flagged']} of {t['inside']} ({100 * s:.2f} %)")
    for model_dir in ("fusion", "fusion_unrefined"):
        for group, names in GROUPS.items():
            t = pooled_edges(shipped, model_dir, names)
            for coord, key in (("Δd", "d_within"), ("Δθ", "theta_within")):
                s = share(t[key], t["covered_frames"])
                check(f"{model_dir} {group}: ±2σ coverage of {coord} within 90-98 %", s is not None and 0.90 <= s <= 0.98,
                      f"{t[key]} of {t['covered_frames']}" + ("" if s is None else f" ({100 * s:.1f} %)"))
    for c in checks:
        print(f"{'PASS' if c['pass'] else 'FAIL'}  {c['criterion']}: {c['detail']}")
    print(f"{sum(c['pass'] for c in checks)} of {len(checks)} criteria met")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"checks": checks}, fh, indent=1)


if __name__ == "__main__":
    main()
