#!/usr/bin/env bash
# Two or more engine builds (or settings) against each other and against ONNX Runtime, alternated in
# short rounds (this machine is shared and noisy): each round runs ONNX Runtime at THREADS threads
# (bench/onnxruntime_peer.js, 40 frames) and then every NAME=FUSION_BENCH[:ENV=VALUE ...] on one
# fusion_bench frame tier; prints per name the median ms over rounds and the median of the per-round
# ratios ONNX Runtime / engine: how docs/performance.md compares two builds.
#   bench/compare_builds.sh MODEL.fwt MODEL.onnx NAME=BINARY[:ENV=VALUE] ...
#   e.g. bench/compare_builds.sh m.fwt m.onnx old=/tmp/fusion_bench_old new=build/bench/fusion_bench \
#        noamx=build/bench/fusion_bench:FUSION_BENCH_AMX=0
#   FUSION_COMPARE_ROUNDS (6), FUSION_COMPARE_TIER (frame_bf16: frame, frame_bf16 or frame_int8),
#   FUSION_COMPARE_THREADS (2), FUSION_COMPARE_ISA (avx512). ONNX Runtime as bench/compare_peers.sh
#   installs it (build/ort-peer). Benchmarks measure; nothing here passes or fails.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[ $# -ge 3 ] || { echo "usage: $0 MODEL.fwt MODEL.onnx NAME=BINARY[:ENV=VALUE] ..." >&2; exit 2; }
weights=$1 onnx=$2
shift 2
[ -f "$weights" ] || { echo "$0: $weights: expected a weight file, found none" >&2; exit 2; }
[ -f "$onnx" ] || { echo "$0: $onnx: expected an ONNX model (tools/export_onnx.py), found none" >&2; exit 2; }
rounds=${FUSION_COMPARE_ROUNDS:-6} tier=${FUSION_COMPARE_TIER:-frame_bf16}
threads=${FUSION_COMPARE_THREADS:-2} isa=${FUSION_COMPARE_ISA:-avx512}
export NODE_PATH=$PWD/build/ort-peer/node_modules
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for r in $(seq "$rounds"); do
  echo "ort $(node bench/onnxruntime_peer.js "$onnx" "$threads" 40 |
    /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["mean_ms"])')" >> "$out"
  for spec in "$@"; do
    name=${spec%%=*} rest=${spec#*=}
    bin=${rest%%:*} envs=
    [[ "$rest" == *:* ]] && envs=${rest#*:}
    [ -x "$bin" ] || { echo "$0: $bin: expected a fusion_bench binary, found none" >&2; exit 2; }
    ms=$(env $envs FUSION_BENCH_WEIGHTS="$weights" "$bin" --benchmark_filter="^$tier/$isa/threads:$threads/" \
           --benchmark_min_time=0.5 2>/dev/null | awk -v t="^$tier/" '$0 ~ t {print $2}')
    echo "$name $ms" | tee -a "$out"
  done
done
/usr/bin/python3 - "$out" <<'PY'
import collections, statistics, sys
d = collections.OrderedDict()
for line in open(sys.argv[1]):
    n, v = line.split()
    d.setdefault(n, []).append(float(v))
ort = d["ort"]
for n, v in d.items():
    extra = ""
    if n != "ort":
        ratios = [o / x for o, x in zip(ort, v)]
        extra = "ratio median %.3f  rounds %s" % (statistics.median(ratios), " ".join("%.2f" % x for x in ratios))
    print("%-10s median %.3f ms  %s" % (n, statistics.median(v), extra))
PY
