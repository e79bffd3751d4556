#!/usr/bin/env bash
# fusion_bench against PyTorch on the same weights, in one run, and the ratio table.
#   bench/compare_torch.sh [CHECKPOINT.pt]    (default: a random paper-size fusion-v1, seed 1)
# Exports the checkpoint (f32), then alternates PyTorch (bench/torch_baseline.py, 2 threads) and
# the engine (fusion_bench frame/<isa>/threads:2 on every path) twice, and prints p50s and ratios.
# Needs a Release build in build/ and /usr/bin/python3 with torch.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
ckpt=${1:-}
if [ -z "$ckpt" ]; then
  ckpt=$work/random_fusion.pt
  /usr/bin/python3 tools/make_random_checkpoint.py --kind fusion --config paper --seed 1 "$ckpt" > /dev/null
fi
/usr/bin/python3 tools/export_weights.py "$ckpt" "$work/model.fwt" > /dev/null
for round in 1 2; do
  PYTHONPATH=tools /usr/bin/python3 bench/torch_baseline.py "$ckpt" --threads 2 --frames 200 --json > "$work/torch_$round.json"
  FUSION_BENCH_WEIGHTS=$work/model.fwt build/bench/fusion_bench --benchmark_filter='^frame(_bf16)?/.*threads:2' \
      --benchmark_repetitions=3 --benchmark_format=json 2>/dev/null > "$work/engine_$round.json"
done
/usr/bin/python3 - "$work" <<'PY'
import json, sys, glob, statistics
w = sys.argv[1]
torch_runs = [json.load(open(f)) for f in sorted(glob.glob(f"{w}/torch_*.json"))]
engine_runs = [json.load(open(f)) for f in sorted(glob.glob(f"{w}/engine_*.json"))]
print(f"machine: {engine_runs[0]['context'].get('host_name', '?')}, {engine_runs[0]['context']['num_cpus']} CPUs, "
      f"torch {torch_runs[0]['torch']}, 2 threads, batch 1, same weights")
variants = [k for k in ("eager", "folded", "frozen") if k in torch_runs[0]]
torch_p50 = {k: statistics.median(r[k]["p50_ms"] for r in torch_runs) for k in variants}
best_torch = min(torch_p50.values())
engine = {}
for r in engine_runs:
    for b in r["benchmarks"]:
        if b.get("run_type") == "aggregate" and b["aggregate_name"] == "median":
            parts = b["run_name"].split("/")
            engine.setdefault(parts[1] + (" bf16" if parts[0] == "frame_bf16" else " f32"), []).append(b["real_time"])
print(f"{'peer':28s} {'p50 ms':>8s} {'PyTorch best / this':>20s}")
for k in variants:
    print(f"{'torch ' + k:28s} {torch_p50[k]:8.2f} {best_torch / torch_p50[k]:20.2f}")
for isa, times in engine.items():
    t = statistics.median(times)
    print(f"{'fusion engine ' + isa:28s} {t:8.2f} {best_torch / t:20.2f}")
PY
