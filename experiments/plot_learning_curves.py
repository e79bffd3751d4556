#!/usr/bin/env python3
"""Learning curves from tools/train.py runs: validation σ_t and σ_r against training pairs seen and
against training time, one line per run; with --volume, the last epoch's σ of each run that saw as
many pairs as the first one (equal compute) against the number of distinct training pairs it could
draw from (its --max-pairs, else its whole set).

    PYTHONPATH=tools /usr/bin/python3 experiments/plot_learning_curves.py --out FIG.png [--volume] [--title T] LABEL=RUN_DIR[,RUN_DIR...] ...

Several RUN_DIRs after one LABEL are a chain of warm starts (train.py --warm-start, each from the one
before): one line, each run's pairs and minutes counted after all those of the runs before it (the
compute spent, every epoch included).

RUN_DIR holds train_log.jsonl (one JSON object per epoch: pairs_seen, elapsed_seconds, sigma_t_soft_m,
sigma_r_soft_deg, ...) and last.pt (whose "run" gives the data volume). Prints each run's last and
best epoch as a table row too, so the figures can be quoted with the command that made them.
"""
import argparse
import json
import os

import matplotlib

from fusionpy import errors

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def fail(msg: str) -> None:
    errors.fail("plot_learning_curves.py", msg)


def read_log(run_dir: str) -> list:
    path = os.path.join(run_dir, "train_log.jsonl")
    if not os.path.isfile(path):
        fail(f"{path}: expected the train_log.jsonl of a tools/train.py run, found nothing")
    rows = []
    with open(path) as fh:
        for n, line in enumerate(fh, 1):
            if not line.strip():
                continue
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError as e:
                fail(f"{path}: line {n}: expected JSON, found a parse error: {e.msg}")
    if not rows:
        fail(f"{path}: expected at least one epoch, found none")
    for key in ("pairs_seen", "elapsed_seconds", "sigma_t_soft_m", "sigma_r_soft_deg"):
        if key not in rows[-1]:
            fail(f"{path}: field {key}: expected present (a log of this tools/train.py), found missing")
    return rows


def data_volume(run_dir: str, rows: list) -> int:
    """Distinct training pairs of the run: its --max-pairs when set, else pairs per pass."""
    from fusionpy import safe_checkpoint  # only for --volume (imports torch)
    try:
        ckpt = safe_checkpoint.load(os.path.join(run_dir, "last.pt"))
    except safe_checkpoint.CheckpointError as e:
        fail(str(e))
    run = ckpt.get("run", {})
    if run.get("max_pairs", 0):
        return int(run["max_pairs"])
    return int(rows[0].get("train_set_pairs", rows[0]["train_pairs"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="PNG to write")
    ap.add_argument("--title", default="validation error while training")
    ap.add_argument("--volume", action="store_true", help="add σ against data volume (one point per run)")
    ap.add_argument("runs", nargs="+", metavar="LABEL=RUN_DIR")
    args = ap.parse_args()
    runs = []
    for spec in args.runs:
        if "=" not in spec:
            fail(f"{spec}: expected LABEL=RUN_DIR")
        label, dirs = spec.split("=", 1)
        rows, pairs, seconds = [], 0, 0.0
        for d in dirs.split(","):
            part = read_log(d)
            rows += [dict(r, pairs_seen=r["pairs_seen"] + pairs, elapsed_seconds=r["elapsed_seconds"] + seconds)
                     for r in part]
            pairs, seconds = rows[-1]["pairs_seen"], rows[-1]["elapsed_seconds"]
        runs.append((label, dirs.split(",")[-1], rows))

    cols = 3 if args.volume else 2
    fig, axes = plt.subplots(2, cols, figsize=(5 * cols, 7), squeeze=False)
    print("| run | epochs | pairs seen | minutes | σ_t m (last) | σ_r ° (last) | σ_t m (best) | σ_r ° (best) |")
    print("|---|---|---|---|---|---|---|---|")
    for label, d, rows in runs:
        x_pairs = [r["pairs_seen"] for r in rows]
        x_min = [r["elapsed_seconds"] / 60 for r in rows]
        st = [r["sigma_t_soft_m"] for r in rows]
        sr = [r["sigma_r_soft_deg"] for r in rows]
        for row, ys in enumerate((st, sr)):
            axes[row][0].plot(x_pairs, ys, marker=".", label=label)
            axes[row][1].plot(x_min, ys, marker=".", label=label)
        best = min(rows, key=lambda r: r["val_loss"])
        print(f"| {label} | {len(rows)} | {x_pairs[-1]} | {x_min[-1]:.1f} | {st[-1]:.4f} | {sr[-1]:.4f} | "
              f"{best['sigma_t_soft_m']:.4f} | {best['sigma_r_soft_deg']:.4f} |")
    if args.volume:
        compute = runs[0][2][-1]["pairs_seen"]      # equal compute: runs that saw as many pairs as the first
        pts = sorted((data_volume(d, rows), rows[-1]) for _, d, rows in runs if rows[-1]["pairs_seen"] == compute)
        for row, key in enumerate(("sigma_t_soft_m", "sigma_r_soft_deg")):
            axes[row][2].plot([p[0] for p in pts], [p[1][key] for p in pts], marker="o")
            axes[row][2].set_xscale("log")
            axes[row][2].set_xlabel("distinct training pairs (log)")
        axes[0][2].set_title(f"after {compute} pairs, against data volume")
    for row, name in enumerate(("σ_t (m)", "σ_r (°)")):
        axes[row][0].set_ylabel(f"validation {name}")
        for c in range(cols):
            axes[row][c].grid(True, alpha=0.3)
            axes[row][c].set_yscale("log")
    axes[1][0].set_xlabel("training pairs seen")
    axes[1][1].set_xlabel("training minutes (one CPU thread unless noted)")
    axes[0][0].legend(fontsize=8)
    fig.suptitle(args.title)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
