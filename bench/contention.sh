#!/usr/bin/env bash
# The frame beside a busy neighbour: fusion_bench's whole-frame tier (frame/<isa>/threads:T, paper
# size, fp32) quiet and with a CPU-bound process started by this script on the same cores, at nice 0
# and at nice 19, and a PyTorch training-like process at nice 19 (bench/training_neighbour.py), for 1 and 2 threads; one or more engine builds side by side (e.g. before and after
# a threading change) and ONNX Runtime on an ONNX model of the same network (NAME=MODEL.onnx:
# bench/onnxruntime_peer.js, onnxruntime-node on NODE_PATH as bench/compare_peers.sh installs it),
# alternated in every round. Each measurement times FUSION_CONTENTION_FRAMES frames one by one
# (fusion_bench's frame_tail tier; the ONNX peer the same way) and gives their mean, p50 and p99.
# Prints the raw rounds and, per case, the median over rounds (robust to one noisy round) of each.
#   bench/contention.sh [NAME=FUSION_BENCH|NAME=MODEL.onnx ...]   (default: engine=build/bench/fusion_bench)
#   FUSION_CONTENTION_ROUNDS (3), FUSION_CONTENTION_ISA (avx512 when the CPU has it, else avx2),
#   FUSION_CONTENTION_REST_S (0): seconds of rest (nothing started) before each condition of each
#   round. On a shared VM the tails beside a nice-0 loop grow the longer both CPUs have been
#   saturated, for the 1-thread engine too, and come back after a rest (docs/performance.md): with
#   a rest every condition starts from the same machine state.
#   FUSION_CONTENTION_JSON (a file to write the raw rounds to, for docs/performance.md:
#   tools/render_docs.py), FUSION_CONTENTION_FRAMES (150 frames per measurement), FUSION_CONTENTION_PRECISION (f32; bf16 or
#   int8: the engines run frame_tail_bf16 / frame_tail_int8, int8 on a calibrated FUSION_BENCH_WEIGHTS;
#   ONNX Runtime stays fp32, the runtime a user would pick instead)
# The neighbour is one process (the ECU case: a logger or a planner waking up, a training run): a
# shell busy loop (nice0, nice19) or bench/training_neighbour.py (train19: one torch thread); it is
# stopped after each measurement. FUSION_CONTENTION_CONDITIONS (default "quiet nice0 nice19 train19").
# In each condition, beside the same neighbour, build/bench/cpu_gap_probe (when built) measures for
# 2 s what the machine takes from a thread per CPU, and gives the p99 / p50 no placement could beat
# for a frame of the first engine's 2-thread p50 (printed after the table, median of the rounds).
# Benchmarks measure; nothing here passes or fails.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
engines=("$@")
[ ${#engines[@]} -eq 0 ] && engines=(engine=build/bench/fusion_bench)
rounds=${FUSION_CONTENTION_ROUNDS:-3}
rest=${FUSION_CONTENTION_REST_S:-0}
[[ "$rest" =~ ^[0-9]+$ ]] || { echo "$0: FUSION_CONTENTION_REST_S: expected whole seconds >= 0, found '$rest'" >&2; exit 2; }
frames=${FUSION_CONTENTION_FRAMES:-150}
isa=${FUSION_CONTENTION_ISA:-$(grep -qw avx512f /proc/cpuinfo && echo avx512 || echo avx2)}
case ${FUSION_CONTENTION_PRECISION:-f32} in
  f32) tier=frame_tail ;;
  bf16|int8) tier=frame_tail_$FUSION_CONTENTION_PRECISION ;;
  *) echo "$0: FUSION_CONTENTION_PRECISION: expected f32, bf16 or int8, found '$FUSION_CONTENTION_PRECISION'" >&2; exit 2 ;;
esac
for e in "${engines[@]}"; do
  [ -x "${e#*=}" ] || [[ "${e#*=}" == *.onnx && -f "${e#*=}" ]] ||
    { echo "$0: ${e#*=}: expected a fusion_bench binary or an .onnx model (NAME=PATH), found none" >&2; exit 2; }
done
out=$(mktemp)
probe_out=$(mktemp)
probe=build/bench/cpu_gap_probe
trap 'rm -f "$out" "$probe_out"; [ -n "${busy:-}" ] && kill "$busy" 2>/dev/null || true' EXIT

measure() {  # NAME BINARY|MODEL.onnx THREADS -> "mean p50 p99" ms per frame
  if [[ "$2" == *.onnx ]]; then
    node bench/onnxruntime_peer.js "$2" "$3" "$frames" |
      /usr/bin/python3 -c 'import json,sys; j = json.load(sys.stdin); print("%.2f %.2f %.2f" % (j["mean_ms"], j["p50_ms"], j["p99_ms"]))'
    return
  fi
  FUSION_BENCH_TAIL_FRAMES=$frames "$2" --benchmark_filter="^$tier/$isa/threads:$3/" --benchmark_format=json 2>/dev/null |
    /usr/bin/python3 -c 'import json,sys; b = json.load(sys.stdin)["benchmarks"][0]; print("%.2f %.2f %.2f" % (b["mean_ms"], b["p50_ms"], b["p99_ms"]))'
}

echo "round condition threads engine mean_ms p50_ms p99_ms" > "$out"
for round in $(seq 1 "$rounds"); do
  for condition in ${FUSION_CONTENTION_CONDITIONS:-quiet nice0 nice19 train19}; do
    sleep "$rest"
    busy=
    case $condition in
      quiet) ;;
      nice0) bash -c 'while :; do :; done' & busy=$! ;;
      nice19) nice -n 19 bash -c 'while :; do :; done' & busy=$! ;;
      train19) nice -n 19 /usr/bin/python3 bench/training_neighbour.py & busy=$!; sleep 2 ;;  # past torch's import
      *) echo "$0: FUSION_CONTENTION_CONDITIONS: expected quiet, nice0, nice19 or train19, found '$condition'" >&2; exit 2 ;;
    esac
    for threads in 1 2; do
      for e in "${engines[@]}"; do
        ms=$(measure "${e%%=*}" "${e#*=}" "$threads")
        echo "$round $condition $threads ${e%%=*} $ms" | tee -a "$out"
      done
    done
    if [ -x "$probe" ]; then  # the bound beside the same neighbour, for the first engine's 2-thread p50
      frame_ms=$(awk -v r="$round" -v c="$condition" -v e="${engines[0]%%=*}" '$1 == r && $2 == c && $3 == 2 && $4 == e { print $6 }' "$out")
      bounds=$("$probe" --seconds 2 --frame-ms "$frame_ms" | sed -n 's/.*threads: \([0-9.]*\) with every gap.*; \([0-9.]*\) with the unseen.*/\1 \2/p')
      echo "$round $condition $frame_ms $bounds" | tee -a "$probe_out" | sed 's/^/probe: /'
    fi
    [ -n "$busy" ] && { kill "$busy"; wait "$busy" 2>/dev/null || true; }
    busy=
  done
done
/usr/bin/python3 - "$out" "$isa" "${FUSION_CONTENTION_PRECISION:-f32}" "$probe_out" "${FUSION_CONTENTION_JSON:-}" "$frames" <<'PY'
import collections, json, os, statistics, sys
rows = [l.split() for l in open(sys.argv[1]).read().splitlines()[1:]]
if sys.argv[5]:  # FUSION_CONTENTION_JSON: the raw rounds for the docs (tools/render_docs.py `contention`)
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "unknown")
    doc = {"command": "bench/contention.sh", "isa": sys.argv[2], "precision": sys.argv[3], "frames_per_measurement": int(sys.argv[6]),
           "cpu": cpu, "cores": os.cpu_count(),
           "rounds": [{"round": int(r), "condition": c, "threads": int(t), "runtime": n, "mean_ms": float(m),
                       "p50_ms": float(p50), "p99_ms": float(p99)} for r, c, t, n, m, p50, p99 in rows]}
    with open(sys.argv[5], "w") as fh:
        json.dump(doc, fh, indent=2)
        fh.write("\n")
cases = collections.OrderedDict()
for rnd, cond, threads, name, mean, p50, p99 in rows:
    cases.setdefault((cond, threads), collections.OrderedDict()).setdefault(name, []).append(
        (float(mean), float(p50), float(p99)))
names = list(next(iter(cases.values())).keys())
n_rounds = len(next(iter(next(iter(cases.values())).values())))
print(f"\nframe/{sys.argv[2]}, paper size, engines in {sys.argv[3]} (ONNX Runtime fp32), ms per frame (mean / p50 / p99), median of {n_rounds} rounds")
print(f"{'neighbour':10s} {'threads':>7s} " + " ".join(f"{n:>22s}" for n in names))
for (cond, threads), per in cases.items():
    cell = lambda v: "%6.2f / %6.2f / %6.2f" % tuple(statistics.median(x[i] for x in v) for i in range(3))  # noqa: E731
    print(f"{cond:10s} {threads:>7s} " + " ".join(f"{cell(per[n]):>22s}" for n in names))
probe = collections.OrderedDict()
for line in open(sys.argv[4]).read().splitlines():
    words = line.split()
    if len(words) == 5:
        probe.setdefault(words[1], []).append((float(words[3]), float(words[4])))
if probe:
    print(f"\ncpu_gap_probe beside the same neighbour, a frame of {names[0]}'s 2-thread p50: the p99 / p50 no placement"
          " could beat (every gap shared perfectly), and with the gaps no scheduler sees (interrupts, the hypervisor)"
          f" in full; median of {n_rounds} rounds")
    for cond, v in probe.items():
        print(f"{cond:10s} {statistics.median(x[0] for x in v):6.3f} {statistics.median(x[1] for x in v):6.3f}")
PY
