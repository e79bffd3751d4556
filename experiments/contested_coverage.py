"""±2σ coverage of the Odometer's spreads without and with the contested frames' share, per group of
worlds, from two tools/edge_report.py reports over the same runs (experiments/contested_spreads.sh).

    python3 experiments/contested_coverage.py EDGES_OFF_JSON EDGES_ON_JSON [--command CMD] [--json OUT]

Each report's keys are runs named SPLIT/NAME (validation/val-04, fresh/fresh-07-w1, ...). The
groups: the validation worlds of the spread fit, the validation relief worlds, and per development
split its city (07, 10) and highway (01, 01-fast) worlds. A frame counts where edge_report.py
counts it (estimated, not held, not motion_out_of_range). Prints one line per group; --json writes
{"command", "groups": [{"group", "runs", "frames", "off": {"d", "theta"}, "on": {"d", "theta"}}]}.
Standard library only.
"""
import argparse
import re

from fusionpy import errors, json_file

TOOL = "contested_coverage"


def group_of(run: str) -> str:
    split, _, name = run.partition("/")
    if not name:
        errors.fail(TOOL, f"{run}: expected a run named SPLIT/NAME (experiments/contested_spreads.sh), found no '/'")
    if split == "validation":
        return "validation, relief worlds" if name.startswith("val-relief") else "validation, the spread fit's worlds"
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
        g = out.setdefault(group_of(run), {"runs": 0, "frames": 0, "d": 0, "theta": 0})
        g["runs"] += 1
        g["frames"] += c["frames"]
        g["d"] += c.get("delta_d_within_2_spreads", 0)
        g["theta"] += c.get("delta_theta_within_2_spreads", 0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("off", help="edge_report.py --json over the runs with --contested-share 0")
    ap.add_argument("on", help="the same over the runs with the default share")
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
               "off": {"d": off[g]["d"] / n, "theta": off[g]["theta"] / n} if n else None,
               "on": {"d": on[g]["d"] / n, "theta": on[g]["theta"] / n} if n else None}
        groups.append(row)
        if n:
            print(f"{g}: {n} frames, Δd {100 * row['off']['d']:.1f} -> {100 * row['on']['d']:.1f} %, "
                  f"Δθ {100 * row['off']['theta']:.1f} -> {100 * row['on']['theta']:.1f} %")
    if a.json:
        json_file.save(TOOL, a.json, {"command": a.command, "groups": groups})


if __name__ == "__main__":
    main()
