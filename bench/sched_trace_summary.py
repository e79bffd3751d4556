#!/usr/bin/env python3
"""Summary of a scheduler trace written by bench/sched_trace.sh: frames (from fusion_bench's
`fusion_frame begin|end` markers), their p50 / p99, how long other tasks ran on the two CPUs
inside frames (by name: the neighbour is `bash` or `python3`), how long the CPUs were idle inside
frames, and the sched events of the slowest frames, in ms from the frame's begin.
  bench/sched_trace_summary.py TRACE [--slowest N (3)]"""
import argparse
import collections
import re
import sys

LINE = re.compile(r"^\s*(.+?)-(\d+)\s+\[(\d+)\]\s+\S+\s+([\d.]+):\s+(\w+):\s+(.*)$")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trace")
    ap.add_argument("--slowest", type=int, default=3)
    a = ap.parse_args()
    events = []
    with open(a.trace) as f:
        for line in f:
            m = LINE.match(line)
            if m:
                comm, pid, cpu, t, kind, rest = m.groups()
                events.append((float(t), int(cpu), comm, kind, rest))
    frames = []  # (begin, end, ms)
    begin = None
    for t, _, _, kind, rest in events:
        if kind != "tracing_mark_write":
            continue
        words = rest.split()
        if len(words) >= 3 and words[0] == "fusion_frame" and words[1] == "begin":
            begin = t
        elif len(words) >= 4 and words[0] == "fusion_frame" and words[1] == "end" and begin is not None:
            frames.append((begin, t, float(words[3])))
            begin = None
    if not frames:
        print(f"{a.trace}: expected fusion_frame markers (FUSION_BENCH_TRACE_MARKER), found none", file=sys.stderr)
        return 1
    ms = sorted(f[2] for f in frames)
    print(f"{len(frames)} frames, p50 {ms[len(ms) // 2]:.3f} ms, p99 {ms[len(ms) * 99 // 100]:.3f} ms, max {ms[-1]:.3f} ms")
    # Who ran on each CPU between switches, clipped to the frames.
    spans = []  # (cpu, comm, start, end)
    running = {}
    for t, cpu, _, kind, rest in events:
        if kind != "sched_switch":
            continue
        nxt = re.search(r"next_comm=(.+?) next_pid=", rest)
        if cpu in running:
            spans.append((cpu, running[cpu][0], running[cpu][1], t))
        running[cpu] = (nxt.group(1) if nxt else "?", t)
    inside = collections.Counter()
    runs = collections.Counter()
    fi = 0
    for cpu, comm, s, e in sorted(spans, key=lambda x: x[2]):
        while fi < len(frames) and frames[fi][1] < s:
            fi += 1
        j = fi
        while j < len(frames) and frames[j][0] < e:
            overlap = min(e, frames[j][1]) - max(s, frames[j][0])
            if overlap > 0:
                name = "idle" if comm.startswith("swapper") else comm
                inside[name] += overlap
                runs[name] += 1
            j += 1
    total = sum(f[1] - f[0] for f in frames)
    print(f"inside frames ({1000 * total:.1f} ms on each CPU), other than fusion_bench's threads:")
    for name, sec in inside.most_common():
        if name != "fusion_bench":
            print(f"  {name:24s} {1000 * sec:8.1f} ms in {runs[name]} runs")
    for b, e, d in sorted(frames, key=lambda f: -f[2])[: a.slowest]:
        print(f"--- a slow frame: {d:.3f} ms")
        for t, cpu, comm, kind, rest in events:
            if b <= t <= e and kind != "tracing_mark_write":
                rest = re.sub(r" (prev|next)_prio=\d+", "", rest)
                print(f"  {1000 * (t - b):8.3f} cpu{cpu} {comm:16s} {kind}: {rest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
