#!/usr/bin/env bash
# `fusion run` on hostile inputs and outputs, end to end on tiny generated sequences (paper-size
# models with random weights): one misaligned scan or one image of the wrong size (frame 0's
# included) loses only its frame (--strict stops instead); an IHDR declaring 8000 x 8000 pixels is
# refused from its header, not decoded; an output that is an input, or that cannot be written, is
# an error naming the file; NaN and impossible options are refused; a path too short to score
# reports no t_rel (null and a note), never 0, in `fusion run` and `fusion eval`; a laser or camera
# model's frames are laser_only / camera_only and a camera model's header claims no ICP refinement;
# a thread count above the machine's is warned about; the gated ICP baseline runs over a bad scan.
# Usage: tests/run_hostile_inputs.sh FUSION_BIN WORK_DIR
set -euo pipefail
fusion=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
fail() { echo "run_hostile_inputs: $*"; exit 1; }
json_field() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval('d' + sys.argv[2]))" "$@"; }

"$fusion" sim --out "$work/sim" --sequence 4 --seed 43 --frames 12 --camera network --rings 1 --noise 0 --quiet > /dev/null
"$fusion" random-weights "$work/fusion.fwt" --kind fusion --seed 5 > /dev/null
"$fusion" random-weights "$work/laser.fwt" --kind laser --seed 6 > /dev/null
seq="$work/sim/sequences/04"

# A laser model: its frames are laser_only; 12 frames of a crawl: no 100 m segment, so no t_rel.
"$fusion" run "$work/laser.fwt" "$seq" --out "$work/laser" --json > "$work/laser.json"
[[ $(json_field "$work/laser/summary.json" '["frames_by_status"]["laser_only"]') == 11 ]] || fail "a laser model's frames are not laser_only"
[[ $(json_field "$work/laser/summary.json" '["metrics"]["official"]["t_rel_percent"]') == None ]] || fail "a short path got a t_rel"
grep -q "not enough frames" "$work/laser/summary.json" || fail "a short path has no note"

# One misaligned scan (frame 2): the frame goes in without its scan; --strict stops, naming it.
bad="$work/bad"
cp -r "$work/sim" "$bad"
printf '0123456789abcdefXYZ' > "$bad/sequences/04/velodyne/000002.bin"
"$fusion" run "$work/fusion.fwt" "$bad/sequences/04" --out "$work/run-bad" --json > "$work/bad.json"
[[ $(json_field "$work/run-bad/summary.json" '["unreadable_files"]["scans"]') == 1 ]] || fail "the misaligned scan was not counted"
[[ $(json_field "$work/run-bad/summary.json" '["frames_by_status"]["held"]') -le 2 ]] || fail "one bad scan held more than its two pairs"
if "$fusion" run "$work/fusion.fwt" "$bad/sequences/04" --out "$work/run-strict" --strict 2> "$work/strict.err"; then
    fail "--strict ran over a misaligned scan"
fi
grep -q "000002.bin" "$work/strict.err" || fail "--strict's error does not name the scan: $(cat "$work/strict.err")"

# Frame 0's image of the wrong size, and frame 5's declaring 8000 x 8000 pixels: refused from their
# headers; the camera size is the sequence's, so the other frames run.
python3 - "$bad/sequences/04/image_2" <<'PY'
import struct, sys, zlib
def png(w, h, rows):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))
folder = sys.argv[1]
open(folder + "/000000.png", "wb").write(png(64, 32, (b"\x00" + bytes(64 * 3)) * 32))
open(folder + "/000005.png", "wb").write(png(8000, 8000, b"\x00" * 1000))
PY
"$fusion" run "$work/fusion.fwt" "$bad/sequences/04" --out "$work/run-images" --json > "$work/images.json"
[[ $(json_field "$work/run-images/summary.json" '["unreadable_files"]["images"]') == 2 ]] || fail "the two bad images were not counted"
[[ $(json_field "$work/run-images/summary.json" '["frames_by_status"]["fusion"]') -ge 5 ]] || fail "a bad frame-0 image held the run"
grep -q "not decoded" "$work/run-images/summary.json" || fail "the first unreadable image is not the refused size"

# Outputs: the ground truth as an output, an unwritable frames.csv, a summary that cannot be written.
mkdir -p "$work/clobber"
cp "$work/sim/poses/04.txt" "$work/clobber/poses.txt"
if "$fusion" run "$work/laser.fwt" "$seq" --out "$work/clobber" --poses "$work/clobber/poses.txt" 2> "$work/clobber.err"; then
    fail "--poses OUT/poses.txt was overwritten"
fi
grep -q "overwrite" "$work/clobber.err" || fail "the clobber refusal does not say so: $(cat "$work/clobber.err")"
cmp -s "$work/clobber/poses.txt" "$work/sim/poses/04.txt" || fail "the ground truth changed"
mkdir -p "$work/full"
ln -s /dev/full "$work/full/frames.csv"
if "$fusion" run "$work/laser.fwt" "$seq" --out "$work/full" 2> "$work/full.err"; then
    fail "a failed write of frames.csv passed"
fi
grep -q "frames.csv" "$work/full.err" || fail "the write error does not name frames.csv: $(cat "$work/full.err")"

mkdir -p "$work/full-summary"
ln -s /dev/full "$work/full-summary/summary.json"
if "$fusion" run "$work/laser.fwt" "$seq" --out "$work/full-summary" 2> "$work/full-summary.err"; then
    fail "a failed write of summary.json passed"
fi
grep -q "summary.json" "$work/full-summary.err" || fail "the write error does not name summary.json: $(cat "$work/full-summary.err")"

# fusion eval on a path too short to score: null and a note, not 0.
"$fusion" eval "$work/sim/poses/04.txt" "$work/laser/poses.txt" --json > "$work/eval.json"
python3 - "$work/eval.json" <<'PY' || fail "fusion eval scored a path shorter than 100 m: $(cat "$work/eval.json")"
import json, sys
text = open(sys.argv[1]).read()
assert "not enough frames" in text and '"t_rel_percent": null' in text, text
PY

# A camera model: no ICP refinement, and the header and summary.json say the same.
"$fusion" random-weights "$work/camera.fwt" --kind camera --seed 7 > /dev/null
"$fusion" run "$work/camera.fwt" "$seq" --out "$work/camera" > "$work/camera.out" 2>/dev/null
! grep -q "ICP refinement" "$work/camera.out" || fail "a camera model's header says ICP refinement"
grep -q '"refinement": "none"' "$work/camera/summary.json" || fail "a camera model's summary does not say refinement none"
[[ $(json_field "$work/camera/summary.json" '["frames_by_status"]["camera_only"]') == 11 ]] || fail "a camera model's frames are not camera_only"

# More threads than the machine has: warned.
"$fusion" run "$work/laser.fwt" "$seq" --out "$work/threads" --threads 256 > /dev/null 2> "$work/threads.err"
grep -q "warning: --threads 256" "$work/threads.err" || fail "--threads 256 was not warned about"

# The gated ICP baseline over the misaligned scan: its pairs take the prior, the run goes on.
"$fusion" run icp "$bad/sequences/04" --out "$work/icp-gated" --icp-gate --json > "$work/icp-gated.json"
python3 - "$work/icp-gated/summary.json" <<'PY' || fail "the gated baseline: $(cat "$work/icp-gated/summary.json")"
import json, sys
j = json.load(open(sys.argv[1]))
o = j["pairs_by_outcome"]
assert j["icp_gate"] is True and j["unreadable_files"]["scans"] == 1, j
assert sum(o.values()) == 11 and o["prior"] >= 2, o
PY

# Options.
for bad_option in "--frame-period nan" "--frame-period inf" "--layer 100"; do
    # shellcheck disable=SC2086
    if "$fusion" run "$work/laser.fwt" "$seq" --out "$work/opt" $bad_option 2> "$work/opt.err"; then
        fail "$bad_option was accepted"
    fi
    grep -q -- "${bad_option%% *}" "$work/opt.err" || fail "$bad_option: the error does not name the option: $(cat "$work/opt.err")"
done
echo "run_hostile_inputs: passed"
