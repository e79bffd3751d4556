#!/usr/bin/env python3
"""Summary of a scheduler trace written by bench/sched_trace.sh: frames (from fusion_bench's
`fusion_frame begin|end` markers), their p50 / p99, how long other tasks ran on the two CPUs
inside frames (by name: the neighbour is `bash` or `python3`), how long the CPUs were idle inside
frames, and the sched events of the slowest frames, in ms from the frame's begin. Per slow frame
also the CPU time other tasks took on the two CPUs inside it and its bound: p50 + taken / 2, the
frame a perfect work-sharing team would have had with the CPU time left (the p50 frame's work spread
over both CPUs); and over all frames, the p99 of those bounds: the tail no thread placement could
have beaten beside the same interference.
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
                events.append((float(t), int(cpu), comm, kind, rest, int(pid)))
    frames = []  # (begin, end, ms)
    begin = None
    for t, _, _, kind, rest, _ in events:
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
    # A task's span ends at its switch-out; when that switch was not recorded (on this project's VM
    # the agent `tokio-rt-worker` never has its switch-outs in the trace), at the last event it was
    # seen running, the first event of another task on that CPU
    # starting the next span: a dropped switch can then only shorten other tasks' spans, never
    # lengthen them, so `taken` below never overstates what others took.
    spans = []  # (cpu, comm, start, end)
    running = {}  # cpu -> [comm, pid, start, last seen]
    for t, cpu, comm, kind, rest, pid in events:
        cur = running.get(cpu)
        if cur is not None and pid != cur[1]:  # another task runs here: its switch-in was dropped
            spans.append((cpu, cur[0], cur[2], cur[3]))
            cur = running[cpu] = [comm, pid, t, t]
        elif cur is not None:
            cur[3] = t
        if kind != "sched_switch":
            continue
        nxt = re.search(r"next_comm=(.+?) next_pid=(\d+)", rest)
        if cur is not None:
            spans.append((cpu, cur[0], cur[2], t))
        running[cpu] = [nxt.group(1), int(nxt.group(2)), t, t] if nxt else ["?", -1, t, t]
    inside = collections.Counter()
    runs = collections.Counter()
    taken = [0.0] * len(frames)  # per frame: CPU time of other tasks on the two CPUs inside it (s)
    idle = [0.0] * len(frames)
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
                if name == "idle":
                    idle[j] += overlap
                elif name != "fusion_bench":
                    taken[j] += overlap
            j += 1
    total = sum(f[1] - f[0] for f in frames)
    print(f"inside frames ({1000 * total:.1f} ms on each CPU), other than fusion_bench's threads:")
    for name, sec in inside.most_common():
        if name != "fusion_bench":
            print(f"  {name:24s} {1000 * sec:8.1f} ms in {runs[name]} runs")
    p50 = ms[len(ms) // 2]
    bounds = sorted(p50 + 500 * x for x in taken)
    p99_bound = bounds[len(bounds) * 99 // 100]
    print(f"p99 / p50 {ms[len(ms) * 99 // 100] / p50:.3f}; with every frame at its bound (p50 + taken / 2): "
          f"p99 {p99_bound:.3f} ms, p99 / p50 {p99_bound / p50:.3f}")
    order = sorted(range(len(frames)), key=lambda i: -frames[i][2])
    for i in order[: a.slowest]:
        b, e, d = frames[i]
        bound = p50 + 500 * taken[i]
        print(f"--- a slow frame: {d:.3f} ms; others took {1000 * taken[i]:.3f} ms of CPU in it, the CPUs idled "
              f"{1000 * idle[i]:.3f} ms; bound {bound:.3f} ms ({d / bound:.2f}x of it)")
        for t, cpu, comm, kind, rest, _ in events:
            if b <= t <= e and kind != "tracing_mark_write":
                rest = re.sub(r" (prev|next)_prio=\d+", "", rest)
                print(f"  {1000 * (t - b):8.3f} cpu{cpu} {comm:16s} {kind}: {rest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
