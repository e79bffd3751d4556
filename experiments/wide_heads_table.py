"""The result file of experiments/wide_heads_validation.sh: per weights set and model, the drift of
each validation sequence (`fusion eval --json` of tools/evaluate_validation.sh) and, per group of
sequences (city, fast, turns; relief and more_turns when asked), the mean t_rel and the edge figures of tools/edge_report.py pooled
over the group's runs (frames beyond the paper's heads, flagged, flagged or within 10 %, in-range
frames flagged, ±2σ coverage of the estimated frames); the scan-matching baselines once, and the
2D oracle's mean t_rel per group.

    PYTHONPATH=tools python3 experiments/wide_heads_table.py NAME=OUT_DIR [NAME=OUT_DIR ...] \
        --models fusion fusion_unrefined laser_unrefined --baselines icp icp_gated --json OUT.json

Prints the table that docs/results.md shows (fusionpy.doc_tables.wide_heads). Standard library only.
"""
import argparse
import os

from fusionpy import doc_tables, errors, json_file

GROUPS = {"city": ("val-04", "val-06", "val-drive", "val-highway"),     # val-highway: a city window (docs/results.md)
          "fast": ("val-04-fast-w0", "val-04-fast-w1", "val-04-faster-w0", "val-04-faster-w1"),
          "turns": ("val-turns",),
          "relief": ("val-relief-w0", "val-relief-w1"),   # --groups: only with the val part's relief worlds
          # --groups: only with the valturns part (16 rings: --prefix val16-)
          "more_turns": ("val-turns-w1", "val-turns-w2", "val-turns-w3", "val-turns-w4")}
DEFAULT_GROUPS = ("city", "fast", "turns")


def fail(msg: str) -> None:
    errors.fail("wide_heads_table", msg)


def sequences(eval_json: dict, model: str, where: str) -> dict:
    """{name: {t_rel_percent, r_rel_deg_per_100m, sigma_t_m, sigma_r_deg, frames}} from `fusion eval`."""
    out = {}
    for s in doc_tables.field(eval_json, "sequences"):
        est = os.path.normpath(doc_tables.field(s, "estimate"))
        parent, leaf = os.path.split(os.path.dirname(est))
        if os.path.basename(parent) != model:
            fail(f"{where}: sequence {est}: expected a run under {model}/, found one under {os.path.basename(parent)}/")
        off = doc_tables.field(s, "official")
        oracle = doc_tables.field(s, "oracle_2d")
        out[leaf] = {"t_rel_percent": off["t_rel_percent"] if off["segments"] else None,
                     "oracle_t_rel_percent": oracle["t_rel_percent"] if oracle["segments"] else None,
                     "r_rel_deg_per_100m": off["r_rel_deg_per_100m"] if off["segments"] else None,
                     "sigma_t_m": s["sigma_t_m"], "sigma_r_deg": s["sigma_r_deg"], "frames": s["frames"]}
    return out


def pooled_edges(edges: dict, runs: list) -> dict:
    total = {"beyond_frames": 0, "beyond_flagged": 0, "beyond_flagged_or_within": 0, "beyond_within": 0,
             "inside_frames": 0, "inside_flagged": 0, "covered_frames": 0, "d_within_2_spreads": 0,
             "theta_within_2_spreads": 0}
    for run in runs:
        r = edges[run]
        b, i, c = r["beyond"], r["inside"], r["two_spread_coverage"]
        total["beyond_frames"] += b["frames"]
        total["beyond_flagged"] += b["flagged"]
        total["beyond_within"] += b["within_10_percent"]
        total["beyond_flagged_or_within"] += b["flagged_or_within"]
        total["inside_frames"] += i["frames"]
        total["inside_flagged"] += i["flagged"]
        total["covered_frames"] += c["frames"]
        total["d_within_2_spreads"] += c["delta_d_within_2_spreads"]
        total["theta_within_2_spreads"] += c["delta_theta_within_2_spreads"]
    return total


def mean(values):
    values = [v for v in values if v is not None]
    return sum(values) / len(values) if values else None


def build(sets: list, models: list, baselines: tuple = (), groups_wanted: tuple = DEFAULT_GROUPS,
          prefix: str = "val-") -> dict:
    """sets: NAME=OUT_DIR; models: the rows run per set; baselines: rows that do not depend on the
    weights (scan matching), read from the first set's folder; groups_wanted: which of GROUPS; prefix:
    the worlds' names begin with it instead of "val-" (val16-: the same worlds with 16 rings). The 2D
    oracle comes with every run."""
    unknown = [g for g in groups_wanted if g not in GROUPS]
    if unknown:
        fail(f"--groups: expected some of {', '.join(GROUPS)}, found '{unknown[0]}'")
    chosen = {g: [prefix + n[len("val-"):] for n in GROUPS[g]] for g in groups_wanted}
    out = {"groups": {k: list(v) for k, v in chosen.items()}, "sets": {}, "baselines": {}, "oracle": {}}
    for n, spec in enumerate(sets):
        if "=" not in spec:
            fail(f"{spec}: expected NAME=OUT_DIR")
        name, d = spec.split("=", 1)
        edges_path = os.path.join(d, "edges.json")
        edges = {os.path.normpath(k): v for k, v in json_file.load("wide_heads_table", edges_path, "edge_report.py --json").items()}
        per_model = {}
        for m in list(models) + (list(baselines) if n == 0 else []):
            path = os.path.join(d, f"eval_{m}.json")
            seqs = sequences(json_file.load("wide_heads_table", path, "`fusion eval --json`"), m, path)
            groups = {}
            for g, names in chosen.items():
                missing = [n for n in names if n not in seqs]
                if missing:
                    fail(f"{path}: expected the validation sequence {missing[0]} (group {g}), found none")
                runs = [os.path.normpath(os.path.join(d, m, n)) for n in names]
                lost = [r for r in runs if r not in edges]
                if lost:
                    fail(f"{edges_path}: expected the run {lost[0]}, found none")
                groups[g] = {"t_rel_percent_mean": mean(seqs[n]["t_rel_percent"] for n in names),
                             "edges": pooled_edges(edges, runs)}
                if not out["oracle"].get(g):
                    out["oracle"][g] = mean(seqs[n]["oracle_t_rel_percent"] for n in names)
            (out["baselines"] if m in baselines else per_model)[m] = {"sequences": seqs, "groups": groups}
        out["sets"][name] = per_model
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sets", nargs="+", help="NAME=OUT_DIR: a weights set's tools/evaluate_validation.sh output")
    ap.add_argument("--models", nargs="+", required=True)
    ap.add_argument("--baselines", nargs="*", default=[], help="rows independent of the weights (icp, icp_gated), "
                    "read from the first set's folder")
    ap.add_argument("--groups", nargs="+", default=list(DEFAULT_GROUPS),
                    help=f"the groups of validation worlds (default {' '.join(DEFAULT_GROUPS)}; of {', '.join(GROUPS)})")
    ap.add_argument("--prefix", default="val-", help="the worlds' names begin with this (val16-: 16 rings)")
    ap.add_argument("--json", required=True)
    a = ap.parse_args()
    data = build(a.sets, a.models, tuple(a.baselines), tuple(a.groups), a.prefix)
    json_file.save("wide_heads_table", a.json, data)
    print(doc_tables.wide_heads(data))


if __name__ == "__main__":
    main()
