#!/usr/bin/env bash
# The engine against the runtimes a user would pick instead, on the same weights, in one run:
# PyTorch 1.13 (bench/torch_baseline.py: eager, folded, frozen), ONNX Runtime 1.30 CPU
# (bench/onnxruntime_peer.js on tools/export_onnx.py's model) and the engine (fusion_bench's frame
# tier: fp32 on every kernel path of this CPU, bf16 where it has AVX512_BF16, int8 on every path
# when FUSION_PEER_CALIBRATE names caches to calibrate on; on an Intel AMX CPU bf16 and int8 once
# with AMX, the default, and once without, `_no_amx`), for 1 and 2 threads,
# alternated in FUSION_PEER_ROUNDS short rounds (this machine is shared and noisy). Prints every raw
# round, then per peer the median over rounds and the ratio ONNX Runtime / peer (> 1: faster than
# ONNX Runtime) at the same thread count.
#   bench/compare_peers.sh [CHECKPOINT.pt]   (default: a random paper-size fusion-v1 with the laser
#   recipe's BatchNorm, seed 1).  FUSION_PEER_ROUNDS (5), FUSION_PEER_FRAMES (60 per round),
#   FUSION_PEER_CALIBRATE ("CACHE ..." with images, e.g. DATA_ROOT/cache/camera-00-s0: the int8
#   ranges, export_weights.py --calibrate; without it there is no int8 row).
# Needs build/ (Release), /usr/bin/python3 with torch, node and the npm registry (ONNX Runtime is
# installed with `npm install --ignore-scripts onnxruntime-node@1.30.0` into build/ort-peer, once).
# Figures are the mean ms per frame of each round (google-benchmark's real_time for the engine,
# the timed loop's mean for the others); p99 is printed where the peer reports it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
rounds=${FUSION_PEER_ROUNDS:-5}
frames=${FUSION_PEER_FRAMES:-60}
ort_dir=build/ort-peer
if [ ! -d "$ort_dir/node_modules/onnxruntime-node" ]; then
  mkdir -p "$ort_dir"
  (cd "$ort_dir" && npm install --silent --ignore-scripts onnxruntime-node@1.30.0 > /dev/null)
fi
export NODE_PATH=$PWD/$ort_dir/node_modules
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
ckpt=${1:-}
if [ -z "$ckpt" ]; then
  ckpt=$work/random_fusion.pt
  /usr/bin/python3 tools/make_random_checkpoint.py --kind fusion --config paper --seed 1 --laser-recipe "$ckpt" > /dev/null
fi
calibrate=()
[ -n "${FUSION_PEER_CALIBRATE:-}" ] && calibrate=(--calibrate $FUSION_PEER_CALIBRATE --calibrate-pairs 16)
/usr/bin/python3 tools/export_weights.py "$ckpt" "$work/model.fwt" "${calibrate[@]}" > /dev/null
/usr/bin/python3 tools/export_onnx.py "$ckpt" "$work/model.onnx"
info=$(build/tools/fusion info "$work/model.fwt")
bf16=$(echo "$info" | grep -q "bf16 precision (AVX512_BF16): available" && echo 1 || echo 0)
int8=$(echo "$info" | grep -q "int8 precision: [a-z0-9]* kernels; this file is calibrated" && echo 1 || echo 0)
amx=$(echo "$info" | grep -q "Intel AMX (--amx on" && echo 1 || echo 0)
[ "$int8" = 1 ] || echo "no int8 row: $(echo "$info" | grep "int8 precision" | sed 's/^ *//')" >&2

echo "round peer threads mean_ms p99_ms" > "$work/rounds.txt"
record() { echo "$*" | tee -a "$work/rounds.txt"; }
for round in $(seq 1 "$rounds"); do
  for threads in 1 2; do
    r=$(node bench/onnxruntime_peer.js "$work/model.onnx" "$threads" "$frames")
    record "$round onnxruntime $threads $(echo "$r" | /usr/bin/python3 -c 'import json,sys; d=json.load(sys.stdin); print("%.2f %.2f" % (d["mean_ms"], d["p99_ms"]))')"
    PYTHONPATH=tools /usr/bin/python3 bench/torch_baseline.py "$ckpt" --threads "$threads" --frames "$frames" --json > "$work/torch.json"
    record "$round torch_frozen $threads $(/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1]))["frozen"]; print("%.2f %.2f" % (d["mean_ms"], d["p99_ms"]))' "$work/torch.json")"
    kinds=""
    [ "$bf16" = 1 ] && kinds="_bf16"
    [ "$int8" = 1 ] && kinds="$kinds${kinds:+|}_int8"
    filter="^frame/.*threads:$threads/"
    [ -n "$kinds" ] && filter="^frame($kinds)?/.*threads:$threads/"
    FUSION_BENCH_WEIGHTS=$work/model.fwt build/bench/fusion_bench --benchmark_filter="$filter" --benchmark_min_time=1 \
        --benchmark_format=json 2>/dev/null > "$work/engine.json"
    engine_rows() {  # fusion_bench JSON [NAME SUFFIX] -> "engine_<isa>_<precision><suffix> ms" lines
      /usr/bin/python3 -c '
import json, sys
for b in json.load(open(sys.argv[1]))["benchmarks"]:
    kind, isa = b["run_name"].split("/")[:2]
    precision = {"frame_bf16": "bf16", "frame_int8": "int8"}.get(kind, "fp32")
    print("engine_%s_%s%s %.2f" % (isa, precision, sys.argv[2], b["real_time"]))' "$1" "$2"
    }
    while read -r name ms; do record "$round $name $threads $ms nan"; done < <(engine_rows "$work/engine.json" "")
    # On an AMX CPU, bf16 and int8 again without it (FUSION_BENCH_AMX=0: AVX512_BF16, AVX512-VNNI).
    if [ "$amx" = 1 ] && [ -n "$kinds" ]; then
      FUSION_BENCH_AMX=0 FUSION_BENCH_WEIGHTS=$work/model.fwt build/bench/fusion_bench \
          --benchmark_filter="^frame($kinds)/avx512/threads:$threads/" --benchmark_min_time=1 \
          --benchmark_format=json 2>/dev/null > "$work/engine_no_amx.json"
      while read -r name ms; do record "$round $name $threads $ms nan"; done < <(engine_rows "$work/engine_no_amx.json" "_no_amx")
    fi
  done
done

/usr/bin/python3 - "$work/rounds.txt" "$rounds" <<'PY'
import collections, math, statistics, sys
rows = [l.split() for l in open(sys.argv[1]).read().splitlines()[1:]]
table = collections.OrderedDict()
for rnd, peer, threads, mean, p99 in rows:
    table.setdefault((peer, int(threads)), []).append((float(mean), float(p99)))
print(f"\nmedian over {sys.argv[2]} rounds (mean ms per frame; p99 where reported); ratio = ONNX Runtime / peer")
print(f"{'peer':22s} {'threads':>7s} {'ms':>8s} {'p99':>8s} {'ratio':>7s}")
for (peer, threads), v in table.items():
    ms = statistics.median(m for m, _ in v)
    p99s = [p for _, p in v if not math.isnan(p)]
    ort = statistics.median(m for m, _ in table[("onnxruntime", threads)])
    p99 = f"{statistics.median(p99s):8.2f}" if p99s else f"{'':8s}"
    print(f"{peer:22s} {threads:7d} {ms:8.2f} {p99} {ort / ms:7.2f}")
PY
