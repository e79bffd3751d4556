"""±2σ coverage of the Odometer's spreads without and with a widening of them (the contested frames'
share, experiments/contested_spreads.sh; the cross-check's, experiments/cross_check_spreads.sh), or
with another option that changes the motion too (the standstill, experiments/standstill_study.sh),
per group of worlds, from two tools/edge_report.py reports over the same runs.

    python3 experiments/widening_coverage.py EDGES_OFF_JSON EDGES_ON_JSON [--widening LABEL] [--changes-motion] [--command CMD] [--json OUT]

Each report's keys are runs named SPLIT/NAME (validation/val-04, fresh/fresh-07-w1, ...). The
groups: the validation worlds of the spread fit, the validation relief worlds, and per development
split its city (07, 10) and highway (01, 01-fast) worlds. A frame counts where edge_report.py
counts it (estimated, not held, not motion_out_of_range). Beside the coverage, the pooled AUROC of
the confidence for the group's wrong frames (edge_report.py's confidence_of_wrong_frames; None for a
report without it), the mean of the runs' t_rel (%) and the distance integrated over the standing
car's frames (m, edge_report.py's "standing"; both None for a report without them). Prints one line
per group; --json writes {"command", "widening", "groups": [{"group", "runs", "frames",
"wrong_frames", "standing_frames", "off": {"d", "theta", "auroc", "t_rel_mean", "standing_m"},
"on": {...}}], "motion"}, the option named by --widening (default "contested share 0.5");
--changes-motion records that the option changes the motion integrated ("motion": true), so that
the doc table shows the drift and the standing distance too.
Standard library only.
"""
import argparse
import re

from fusionpy import errors, json_file
from fusionpy.confidence_rank import confidence_auroc

TOOL = "widening_coverage"


def group_of(run: str) -> str:
    split, _, name = run.partition("/")
    if not name:
        errors.fail(TOOL, f"{run}: expected a run named SPLIT/NAME (experiments/contested_spreads.sh), found no '/'")
    if split == "validation":
        return "validation, relief worlds" if name.startswith("val-relief") else "validation, the spread fit's worlds"
    if split == "validation16":   # the same worlds with 16 rings (the val16 part)
        return ("validation (16 rings), relief worlds" if name.startswith("val16-relief")
                else "validation (16 rings), the spread fit's worlds")
    m = re.fullmatch(rf"{re.escape(split)}-(\d\d(?:-fast)?)-w\d+", name)
    if not m:
        errors.fail(TOOL, f"{run}: expected {split}-NN-wW or {split}-NN-fast-wW, found {name!r}")
    return f"{split}, " + ("city (07, 10)" if m.group(1) in ("07", "10") else "highway (01, 01-fast)")


def sums(report: dict, path: str) -> dict:
    out = {}
    for run, r in report.items():
        c = r.get("two_spread_coverage")
        if c is None:
            errors.fail(TOOL, f"{path}: {run}: two_spread_coverage: expected an edge_report.py entry, found none")
        g = out.setdefault(group_of(run), {"runs": 0, "frames": 0, "d": 0, "theta": 0, "wrong": None, "right": None,
                                           "t_rel": [], "standing_frames": 0, "standing_m": []})
        g["runs"] += 1
        if r.get("t_rel_percent") is not None:
            g["t_rel"].append(r["t_rel_percent"])
        if r.get("standing") is not None:
            g["standing_frames"] += r["standing"]["frames"]
            g["standing_m"].append(r["standing"]["integrated_m"])
        g["frames"] += c["frames"]
        g["d"] += c.get("delta_d_within_2_spreads", 0)
        g["theta"] += c.get("delta_theta_within_2_spreads", 0)
        rk = r.get("confidence_of_wrong_frames")
        if rk is not None:
            for k in ("wrong", "right"):
                g[k] = [a + b for a, b in zip(g[k], rk[k])] if g[k] is not None else list(rk[k])
    return out


def auroc(g: dict):
    return None if g["wrong"] is None else confidence_auroc(g["wrong"], g["right"])


def setting(g: dict, n: int) -> dict:
    """One group's figures with or without the option: every run must have t_rel and "standing" for them."""
    runs = g["runs"]
    return {"d": g["d"] / n, "theta": g["theta"] / n, "auroc": auroc(g),
            "t_rel_mean": sum(g["t_rel"]) / runs if len(g["t_rel"]) == runs else None,
            "standing_m": sum(g["standing_m"]) if len(g["standing_m"]) == runs else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("off", help="edge_report.py --json over the runs without the widening (its share at 0)")
    ap.add_argument("on", help="the same over the runs with it")
    ap.add_argument("--widening", default="contested share 0.5", help="what ON adds, as the table names it")
    ap.add_argument("--changes-motion", action="store_true", help="ON changes the motion too (the doc table shows t_rel)")
    ap.add_argument("--command", default="", help="the command that made the runs, recorded in --json")
    ap.add_argument("--json")
    a = ap.parse_args()
    off = sums(json_file.load(TOOL, a.off, "an edge_report.py report"), a.off)
    on = sums(json_file.load(TOOL, a.on, "an edge_report.py report"), a.on)
    if set(off) != set(on) or any(off[g]["frames"] != on[g]["frames"] for g in off):
        errors.fail(TOOL, f"{a.on}: expected the runs and frames of {a.off}, found others")
    groups = []
    for g in sorted(off, key=lambda k: (not k.startswith("validation"), k)):
        n = off[g]["frames"]
        row = {"group": g, "runs": off[g]["runs"], "frames": n,
               "wrong_frames": None if off[g]["wrong"] is None else sum(off[g]["wrong"]),
               "standing_frames": off[g]["standing_frames"],
               "off": setting(off[g], n) if n else None, "on": setting(on[g], n) if n else None}
        groups.append(row)
        if n:
            print(f"{g}: {n} frames, Δd {100 * row['off']['d']:.1f} -> {100 * row['on']['d']:.1f} %, "
                  f"Δθ {100 * row['off']['theta']:.1f} -> {100 * row['on']['theta']:.1f} %" +
                  ("" if row["off"]["auroc"] is None or row["on"]["auroc"] is None else
                   f", wrong frames' confidence AUROC {row['off']['auroc']:.3f} -> {row['on']['auroc']:.3f}") +
                  ("" if row["off"]["t_rel_mean"] is None or row["on"]["t_rel_mean"] is None else
                   f", t_rel {row['off']['t_rel_mean']:.2f} -> {row['on']['t_rel_mean']:.2f} %") +
                  ("" if row["off"]["standing_m"] is None or row["on"]["standing_m"] is None else
                   f", {row['standing_frames']} standing frames {row['off']['standing_m']:.2f} -> "
                   f"{row['on']['standing_m']:.2f} m"))
    if a.json:
        json_file.save(TOOL, a.json, {"command": a.command, "widening": a.widening, "motion": a.changes_motion,
                                          "groups": groups})


if __name__ == "__main__":
    main()
