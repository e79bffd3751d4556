#!/usr/bin/env python3
"""Gather `fusion eval --json` files into one result file for the docs (tools/render_docs.py's `runs`
and `runs_headline` tables): per model, per sequence and pooled, one entry per world.

    collect_runs.py OUT.json --command "CMD" MODEL=EVAL_JSON [MODEL=EVAL_JSON ...]

A model named several times has several worlds (in the order given). Each entry holds the official
t_rel / r_rel, σ_r / σ_t, the 2D oracle of the same ground truth and, when the estimate's folder has
`fusion run`'s summary.json, the median push latency. The sequence is the ground-truth file's name
(07.txt: 07). Standard library only: tools/demo.sh runs it with any python3.
"""
import argparse
import os
import platform
import subprocess

from fusionpy import errors, json_file

TOOL = "collect_runs.py"


def entry(e: dict, where: str, latency) -> dict:
    try:
        return {"t_rel_percent": e["official"]["t_rel_percent"], "r_rel_deg_per_100m": e["official"]["r_rel_deg_per_100m"],
                "sigma_r_deg": e["sigma_r_deg"], "sigma_t_m": e["sigma_t_m"],
                "oracle_t_rel_percent": e["oracle_2d"]["t_rel_percent"],
                "oracle_r_rel_deg_per_100m": e["oracle_2d"]["r_rel_deg_per_100m"], "push_p50_ms": latency}
    except (KeyError, TypeError) as err:
        errors.fail(TOOL, f"{where}: expected the fields of `fusion eval --json` (official, oracle_2d, sigma_r_deg, "
                          f"sigma_t_m), found none for {err}")


def push_p50(estimate: str):
    summary = os.path.join(os.path.dirname(estimate), "summary.json")
    if not os.path.isfile(summary):
        return None
    return json_file.load(TOOL, summary, "`fusion run`").get("latency_ms", {}).get("push", {}).get("p50")


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="the result file to write")
    ap.add_argument("runs", nargs="+", metavar="MODEL=EVAL_JSON", help="a model's `fusion eval --json` file (one world)")
    ap.add_argument("--command", required=True, help="the command that made the runs (stored for the docs)")
    a = ap.parse_args()
    models = {}
    for arg in a.runs:
        model, sep, path = arg.partition("=")
        if not sep or not model or not path:
            errors.fail(TOOL, f"argument '{arg}': expected MODEL=EVAL_JSON")
        ev = json_file.load(TOOL, path, "`fusion eval --json`")
        seqs = models.setdefault(model, {"sequences": {}})["sequences"]
        for n, s in enumerate(ev.get("sequences", [])):
            name = os.path.basename(s.get("ground_truth", f"sequence {n}")).rsplit(".", 1)[0]
            seqs.setdefault(name, []).append(entry(s, f"{path}: sequences[{n}]", push_p50(s.get("estimate", ""))))
        if len(ev.get("sequences", [])) > 1:
            seqs.setdefault("pooled", []).append(entry(ev.get("pooled"), f"{path}: pooled", None))
    json_file.save(TOOL, a.out, {"command": a.command, "commit": commit(), "cpu": cpu_name(),
                                 "cores": os.cpu_count(), "models": models})
    print(f"{a.out}: {len(models)} models")


if __name__ == "__main__":
    main()
