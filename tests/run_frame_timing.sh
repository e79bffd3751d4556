#!/usr/bin/env bash
# `fusion run` and the time between frames, end to end on a tiny generated sequence (laser only,
# a paper-size laser model with random weights): a sequence at 10 Hz runs; with every 4th frame
# dropped (tools/drop_frames.py) the pairs across a dropped frame are estimated and counted, none
# held; with the timestamps in milliseconds, or at 2 Hz, the run is refused before its first frame
# with an error naming times.txt, and writes no poses.
# Usage: tests/run_frame_timing.sh FUSION_BIN WORK_DIR
set -euo pipefail
fusion=$1
work=$2
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
rm -rf "$work"
mkdir -p "$work"
"$fusion" sim --out "$work/sim" --sequence 3 --seed 41 --frames 13 --camera none --rings 1 --quiet > /dev/null
"$fusion" random-weights "$work/laser.fwt" --kind laser --seed 3 > /dev/null
seq="$work/sim/sequences/03"
"$fusion" run "$work/laser.fwt" "$seq" --out "$work/run" --json > "$work/run.json"
grep -q '"frames_after_timestamp_gap": 0' "$work/run.json"
grep -q '"frames_across_missing_frames": 0' "$work/run.json"

PYTHONPATH="$here/../tools" python3 "$here/../tools/drop_frames.py" "$work/sim" 03 "$work/dropped" --every 4 > /dev/null
"$fusion" run "$work/laser.fwt" "$work/dropped/sequences/03" --out "$work/run-dropped" --json > "$work/dropped.json"
grep -q '"frames_across_missing_frames": 3' "$work/dropped.json" || { echo "expected 3 pairs across a dropped frame:"; cat "$work/dropped.json"; exit 1; }
grep -q '"frames_after_timestamp_gap": 0' "$work/dropped.json"
grep -q '"held": 0' "$work/dropped.json"

refused() {  # SCALE EXPECTED_TEXT: times.txt scaled by SCALE must be refused, naming the file and the cause
    local scale=$1 text=$2 copy="$work/scaled-$1"
    rm -rf "$copy"
    cp -r "$work/sim" "$copy"
    awk -v k="$scale" '{ printf "%.6e\n", $1 * k }' "$work/sim/sequences/03/times.txt" > "$copy/sequences/03/times.txt"
    if "$fusion" run "$work/laser.fwt" "$copy/sequences/03" --out "$copy/run" 2> "$copy/err.txt"; then
        echo "times.txt x $scale: expected a refusal, the run passed"; exit 1
    fi
    grep -q "times.txt" "$copy/err.txt" && grep -q "$text" "$copy/err.txt" ||
        { echo "times.txt x $scale: expected an error naming times.txt and '$text', found:"; cat "$copy/err.txt"; exit 1; }
    [[ ! -f "$copy/run/poses.txt" ]] || { echo "times.txt x $scale: poses written by a refused run"; exit 1; }
}
refused 1000 "milliseconds"
refused 5 "frame-period"
# ...and the same 2 Hz stream is accepted when its period is given.
"$fusion" run "$work/laser.fwt" "$work/scaled-5/sequences/03" --out "$work/run-2hz" --frame-period 0.5 --json > "$work/2hz.json"
grep -q '"frames_after_timestamp_gap": 0' "$work/2hz.json"
echo "run_frame_timing: passed"
