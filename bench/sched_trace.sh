#!/usr/bin/env bash
# A Linux scheduler trace of fusion_bench's frame_tail tier beside a neighbour, to see what the
# slow frames were made of: sched_switch / sched_wakeup / sched_migrate_task events from tracefs,
# and a marker at each frame's begin and end (FUSION_BENCH_TRACE_MARKER). Then prints the summary
# of bench/sched_trace_summary.py (the neighbour's time inside frames, the slowest frames' events).
#   bench/sched_trace.sh CONDITION [FRAMES] [OUT]
#   CONDITION: quiet | nice0 | nice19 (a shell busy loop) | train19 (bench/training_neighbour.py)
#   FRAMES (500), OUT (sched_trace_CONDITION.txt); FUSION_TRACE_TIER (frame_tail_bf16),
#   FUSION_TRACE_ISA (avx512 when the CPU has it, else avx2), 2 threads.
# Needs root and tracefs (mounted here at /sys/kernel/tracing when it is not). Benchmarks measure;
# nothing here passes or fails.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[ $# -ge 1 ] || { echo "usage: $0 quiet|nice0|nice19|train19 [FRAMES] [OUT]" >&2; exit 2; }
condition=$1 frames=${2:-500} out=${3:-sched_trace_$1.txt}
tier=${FUSION_TRACE_TIER:-frame_tail_bf16}
isa=${FUSION_TRACE_ISA:-$(grep -qw avx512f /proc/cpuinfo && echo avx512 || echo avx2)}
T=/sys/kernel/tracing
[ -w "$T/trace_marker" ] || mount -t tracefs nodev "$T" 2>/dev/null ||
  { echo "$0: $T: expected a writable tracefs (root), found none" >&2; exit 2; }
[ -x build/bench/fusion_bench ] || { echo "$0: build/bench/fusion_bench: expected a Release build, found none" >&2; exit 2; }
events="sched_switch sched_wakeup sched_migrate_task"
busy=
cleanup() {
  echo 0 > "$T/tracing_on"
  for e in $events; do echo 0 > "$T/events/sched/$e/enable"; done
  [ -n "$busy" ] && { kill "$busy" 2>/dev/null; wait "$busy" 2>/dev/null || true; }
}
trap cleanup EXIT
echo 0 > "$T/tracing_on"
echo > "$T/trace"
echo 65536 > "$T/buffer_size_kb"
for e in $events; do echo 1 > "$T/events/sched/$e/enable"; done
case $condition in
  quiet) ;;
  nice0) bash -c 'while :; do :; done' & busy=$! ;;
  nice19) nice -n 19 bash -c 'while :; do :; done' & busy=$! ;;
  train19) nice -n 19 /usr/bin/python3 bench/training_neighbour.py & busy=$!; sleep 3 ;;
  *) echo "$0: CONDITION: expected quiet, nice0, nice19 or train19, found '$condition'" >&2; exit 2 ;;
esac
sleep 0.5
echo 1 > "$T/tracing_on"
FUSION_BENCH_TAIL_FRAMES=$frames FUSION_BENCH_TRACE_MARKER=$T/trace_marker \
  build/bench/fusion_bench --benchmark_filter="^$tier/$isa/threads:2/" 2>&1 | grep "$tier"
echo 0 > "$T/tracing_on"
cat "$T/trace" > "$out"
/usr/bin/python3 bench/sched_trace_summary.py "$out"
