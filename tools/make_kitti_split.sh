#!/usr/bin/env bash
# The experiment's data (docs/results.md): synthetic KITTI-format sequences along the real KITTI
# ground-truth trajectories and along procedural drives, and their `fusion prep` training caches.
# Every world (the streets, buildings, cars around a trajectory) comes from its seed; no world is
# shared between two parts:
#   laser      training, laser only (--camera none, 1 ring: the laser nearest 0°, the one the
#              pre-processor keeps): the WHOLE of 00 02 03 05 08 09 in FUSION_LASER_WORLDS (4) worlds
#              each (seeds 2000 + 100 w + NN), plus FUSION_DRIVES procedural drives of
#              FUSION_DRIVE_FRAMES frames (seeds 3000 + d: stops, crawls, sharp turns, highway);
#   camera     training with images (--camera network: 416x128, what prep makes of a full frame):
#              FUSION_CAMERA_SEGMENTS segments of FUSION_SEGMENT_FRAMES frames spread along each of
#              00 02 03 05 08 09 (one world each, seeds 4000 + NN), plus two procedural drives of
#              FUSION_SEGMENT_FRAMES, and FUSION_CAMERA_LONG_DRIVES windows of FUSION_CAMERA_LONG_FRAMES
#              frames (seeds 4600 + d) cut from 2500-frame procedural drives where they have the most
#              frames above 1.85 m/frame (tools/drive_window.py): the highway stretches (30-90 s)
#              that the trajectories lack, 71 % of 01's frames, in a world built around the window;
#   mirrored   the turn-balanced complement of laser and camera (tools/mirror_trajectory.py: each
#              trajectory's left-right mirror image, driven in a right-hand-traffic world of its own,
#              the laser sweeping clockwise as before): mirrored-laser-NN-wW, the whole of each
#              mirrored training trajectory in FUSION_LASER_WORLDS worlds (seeds 6000 + 100 w + NN),
#              mirrored-laser-drive-D, the laser part's procedural drives mirrored (seeds 6700 + D:
#              the six drives turn 618° more to the left than to the right in all),
#              and mirrored-camera-NN-sK / mirrored-camera-long-D, the mirror images of the camera
#              segments and long windows above (seeds 6500 + 10 k + NN, 6600 + D; the camera part's
#              poses files first). What train_shipped.sh's turn balance trains on, with --mirror off;
#   turns      sharp turns, the rare end of the rotation labels (the models read turns over 1°/frame
#              short: docs/results.md): procedural drives of fusion sim's `turns` style (short city
#              blocks that nearly all end in a turn, a U-turn or a tight corner: 28 % of the frames
#              over 1°/frame, 11 % over 3°, against 7 % and 2.4 % for the laser part's drives). turns-laser-D:
#              FUSION_TURN_DRIVES (12) drives of FUSION_DRIVE_FRAMES, laser only (seeds 3100 + D);
#              turns-camera-D: FUSION_TURN_CAMERA_DRIVES (6) drives of FUSION_TURN_CAMERA_FRAMES (500),
#              images at network size (seeds 4700 + D). What train_shipped.sh's sharp turns add;
#   worlds     more places (the sharp turns' laser reads new worlds along its own training
#              trajectories long, slow frames above all, and its own training worlds without that
#              bias: docs/results.md):
#              worlds-laser-NN-wW, the whole of 00 02 03 05 08 09 in FUSION_EXTRA_WORLDS (12) more
#              worlds each (seeds 10000 + 100 w + NN), worlds-drive-D, FUSION_EXTRA_DRIVES (12) mixed
#              drives (seeds 11500 + D), and worlds-turns-D, as many turns drives (seeds 11600 + D),
#              of FUSION_DRIVE_FRAMES each; laser only, 1 ring. What train_shipped.sh's more worlds add;
#   fast       the wide heads' domain (train.py --heads wide: Δd up to 4 m, Δθ up to 10° a frame), laser
#              only, 1 ring: fast-laser-NN-wW, the whole of 00 02 03 05 08 09 driven FUSION_FAST_FACTOR
#              (1.7) times faster (tools/speed_up_trajectory.py) in FUSION_FAST_WORLDS (2) worlds each
#              (seeds 14000 + 100 w + NN); fast-drive-D and fast-turns-D, FUSION_FAST_DRIVES (6) procedural
#              drives each of the mixed and the turns style, FUSION_DRIVE_FRAMES long before the speed-up,
#              driven 1.5 times faster (seeds 14600 + D and 14700 + D): highway at 2.85-4.0 m/frame and
#              turns 1.5 times as sharp. With images at network size (after the camera part: its
#              windows' poses files): fast-camera-long-D, the camera part's long windows driven 1.5
#              times faster (seeds 14800 + D: highway at 2.85-4.0 m/frame), and fast-camera-turns-D,
#              FUSION_FAST_CAMERA_TURNS (3) turns drives of FUSION_TURN_CAMERA_FRAMES driven 1.5 times
#              faster (seeds 14900 + D): what the fusion heads of tools/train_wide.sh train on.
#              Each has its turn-balancing mirror image, as the mirrored part's (tools/mirror_trajectory.py
#              of the sped-up poses, a world of its own): fast-mirrored-laser-NN-wW (seeds 15000 + 100 w
#              + NN), fast-mirrored-drive-D (15600 + D), fast-mirrored-turns-D (15700 + D),
#              fast-mirrored-camera-long-D (15800 + D) and fast-mirrored-camera-turns-D (15900 + D).
#              The strides 1 and 2 of training (pairs across a dropped frame) double both again;
#   val        model selection: 04 and 06 whole (trajectories neither trained nor tested), one
#              world each (seeds 5000 + NN), images at network size, plus a procedural drive
#              (val-drive), a window of another (val-highway: meant for 01's speeds, but that
#              drive never leaves the city, at most 1.02 m/frame), 04 driven 1.65 times faster
#              in two worlds (val-04-fast-wW: 01's speeds on a real road's grades),
#              04 driven 2.4 times faster in two more (val-04-faster-wW: 3.5 m/frame on average, at
#              most 3.9, beyond the paper's 2.7 m head) and a turns-style drive (val-turns), and
#              val-relief-wW: a procedural highway window driven 1.5 times faster and given a road
#              relief (tools/add_relief.py), two worlds: the fast highway's crests and dips;
#   relief     the highway's relief at speed, for the extended heads (not in the default parts):
#              relief-laser-D, procedural drives driven 1.5 times faster and given a relief, laser
#              only; relief-camera-D, the fast part's camera windows given a relief, with images;
#   val16      the val worlds again with 16 rings (val16-NAME: same seeds, same worlds), for what
#              reads the rings beside the layer: the ICP baseline on every ring (fusion run icp
#              --icp-scan all-rings) and the refinement's terrain test;
#   valturns   four more sharp-turn validation drives, 16 rings (val16-turns-wW, W = 1..4: each a
#              500-frame turns-style drive in a world of its own, seeds 25600 + 100 W, images at
#              network size; not in the default parts): the turns group of ICP's de-skewing
#              decision, one world being too few (docs/results.md, "De-skewing the scans");
#   gap        diagnosis only (no training, no model selection): gap-NN, the whole of training
#              trajectories 00 and 05 in one more world each (seeds 9000 + NN), laser only, 1 ring.
#              A model's figures there against its figures on its own training worlds (laser-NN-w0)
#              are its world-generalisation gap: same trajectory, same labels, other places
#              (FUSION_VAL_NAMES of tools/evaluate_validation.sh);
#   test       01 07 10 whole, FUSION_TEST_WORLDS worlds each (seeds 7000 + 100 w + NN): full-size
#              images, 16 rings, as a user's recording. These worlds have informed decisions (the
#              refinement, the layer threshold, the edges-of-the-domain measurements) and are a
#              DEVELOPMENT set: report them as such, never as a held-out test;
#   holdout    the first held-out split: holdout-NN-wW, 01 07 10 whole in two worlds each (seeds
#              13000 + 100 w + NN), and holdout-01-fast-wW, 01 driven 1.5 times faster
#              (tools/speed_up_trajectory.py: 3.35 m/frame on average, at most 4.1; 72 % of the frames
#              above the paper's 2.7 m head) in two worlds (seeds 13501 + 100 w); full-size images, 16
#              rings. It was evaluated once, at the end of the extended-heads recipe, and its figures
#              have informed decisions since: a DEVELOPMENT set from then on, reported as such;
#   fresh      the second held-out split, defined before any run on it: the same design in new
#              worlds, fresh-NN-wW (seeds 16000 + 100 w + NN) and fresh-01-fast-wW (seeds 16501 +
#              100 w); full-size images, 16 rings. Evaluated once with the shipped files
#              (FUSION_EVAL_SPLIT=fresh tools/evaluate_shipped.sh; docs/results.md, "The held-out
#              test"); what its runs showed may guide the next work, so it is a DEVELOPMENT set from
#              then on, and a held-out test of a later recipe needs new worlds again;
#   blind      the third held-out split, defined before any run on it, for the spreads of contested
#              frames and what came after the second: the same design in new worlds, blind-NN-wW
#              (seeds 18000 + 100 w + NN) and blind-01-fast-wW (seeds 18501 + 100 w); full-size
#              images, 16 rings. Evaluated once with the shipped files (docs/results.md, "The
#              third held-out test"); the standstill was measured on it after, so it is a
#              DEVELOPMENT set from then on;
#   sealed     the fourth held-out split, defined before any run on it, for the standstill and what
#              came after the third: the same design in new worlds, sealed-NN-wW (seeds 19000 +
#              100 w + NN) and sealed-01-fast-wW (seeds 19501 + 100 w); full-size images, 16 rings.
#              Evaluated once with the shipped files (docs/earlier-held-out-tests.md, "The fourth held-out
#              test"); its frames beyond the heads were read after, so it is a DEVELOPMENT set
#              from then on;
#   unseen     the fifth held-out split, defined before any run on it, for the terrain check and
#              the terrain-free baselines: the same design in new worlds, unseen-NN-wW (seeds
#              20000 + 100 w + NN) and unseen-01-fast-wW (seeds 20501 + 100 w); full-size images,
#              16 rings. Evaluated once with the shipped files (docs/earlier-held-out-tests.md, "The fifth
#              held-out test"); what its runs showed guides the next work, so it is a DEVELOPMENT
#              set from then on;
#   untouched  the sixth held-out split, defined before any run on it, for the networks on the
#              terrain-free layers and what came after the fifth: the same design in new worlds,
#              untouched-NN-wW (seeds 21000 + 100 w + NN) and untouched-01-fast-wW (seeds 21501 +
#              100 w); full-size images, 16 rings. Evaluated once (docs/earlier-held-out-tests.md, "The sixth
#              held-out test"); the spread refit was fitted on it, so it is a DEVELOPMENT set from
#              then on;
#   pristine   the seventh held-out split, defined before any run on it, for the spread refit and
#              what came after the sixth: the same design in new worlds, pristine-NN-wW (seeds
#              22000 + 100 w + NN) and pristine-01-fast-wW (seeds 22501 + 100 w); full-size images,
#              16 rings. Evaluated once (FUSION_EVAL_SPLIT=pristine tools/evaluate_shipped.sh;
#              docs/earlier-held-out-tests.md, "The seventh held-out test") and used for no decision;
#   unopened   the eighth held-out split, defined before any run on it, for the refinement's
#              layer fallback and what came after the seventh: the same design in new worlds,
#              unopened-NN-wW (seeds 23000 + 100 w + NN) and unopened-01-fast-wW (seeds 23501 +
#              100 w); full-size images, 16 rings. Evaluated once (FUSION_EVAL_SPLIT=unopened
#              tools/evaluate_shipped.sh; docs/earlier-held-out-tests.md, "The eighth held-out
#              test") and used for no decision;
#   unvisited  the ninth held-out split, defined before any run on it, for ICP's de-skewing and
#              what came after the eighth: the same design in new worlds, unvisited-NN-wW (seeds
#              24000 + 100 w + NN) and unvisited-01-fast-wW (seeds 24501 + 100 w); full-size
#              images, 16 rings. Evaluated once (FUSION_EVAL_SPLIT=unvisited
#              tools/evaluate_shipped.sh; docs/results.md, "The held-out test") and used for no
#              decision.
# All with firing-azimuth jitter and 2 cm range noise (fusion sim's defaults), no camera noise.
#   FUSION_DATA_PARTS   which parts (default "laser camera mirrored turns worlds fast val val16 gap test"; "test" alone reproduces the
#                       docs/results.md's development table with the shipped weights; "holdout", "fresh", "blind", "sealed", "unseen", "untouched", "pristine", "unopened" and "unvisited" are never
#                       in the default)
#   FUSION_SCAN         terrain-free: instead of each one-ring cache NAME of those parts, the cache
#                       tf-NAME of its terrain-free layers (one_terrain_free below; the training data of
#                       networks that read the terrain-free layer), NAME's images linked where it has
#                       them; the default, layer, makes the parts as described above
#   FUSION_SKIP_IMAGES  1: make only the laser-only sequences of those parts (a first pass, so that laser
#                       training can start while a second pass without it makes the ones with images)
# Usage: tools/make_kitti_split.sh KITTI_TRAJECTORIES_DIR OUT_ROOT
#   OUT_ROOT/sim/NAME/{sequences/NN,poses/NN.txt}   the generated sequences
#   OUT_ROOT/cache/NAME                             their training caches
#   NAME = laser-NN-wW, laser-drive-D, camera-NN-sK, camera-drive-D, camera-long-D,
#          mirrored-laser-NN-wW, mirrored-laser-drive-D, mirrored-camera-NN-sK, mirrored-camera-long-D,
#          turns-laser-D, turns-camera-D, worlds-laser-NN-wW, worlds-drive-D, worlds-turns-D,
#          fast-laser-NN-wW, fast-drive-D, fast-turns-D, fast-camera-long-D, fast-camera-turns-D,
#          fast-mirrored-laser-NN-wW, fast-mirrored-drive-D, fast-mirrored-turns-D,
#          fast-mirrored-camera-long-D, fast-mirrored-camera-turns-D,
#          val-NN, val-drive, val-highway, val-04-fast-wW, val-04-faster-wW, val-turns, val-relief-wW,
#          relief-laser-D, relief-camera-D, val16-*, gap-NN,
#          test-NN-wW, holdout-NN-wW, holdout-01-fast-wW, fresh-NN-wW, fresh-01-fast-wW,
#          blind-NN-wW, blind-01-fast-wW, sealed-NN-wW, sealed-01-fast-wW, unseen-NN-wW, unseen-01-fast-wW,
#          untouched-NN-wW, untouched-01-fast-wW, pristine-NN-wW, pristine-01-fast-wW, unopened-NN-wW,
#          unopened-01-fast-wW, unvisited-NN-wW, unvisited-01-fast-wW
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: $0 KITTI_TRAJECTORIES_DIR OUT_ROOT   (e.g. path/to/kitti/poses data)" >&2
    exit 2
fi
trajectories=$(realpath -m -- "$1")   # paths are the caller's, resolved before the cd below
root=$(realpath -m -- "$2")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
fusion=${FUSION_BIN:-build/tools/fusion}
parts=${FUSION_DATA_PARTS:-laser camera mirrored turns worlds fast val val16 gap test}
laser_worlds=${FUSION_LASER_WORLDS:-4}
drives=${FUSION_DRIVES:-6}
drive_frames=${FUSION_DRIVE_FRAMES:-2500}
segments=${FUSION_CAMERA_SEGMENTS:-2}
segment_frames=${FUSION_SEGMENT_FRAMES:-250}
camera_long_drives=${FUSION_CAMERA_LONG_DRIVES:-6}
camera_long_frames=${FUSION_CAMERA_LONG_FRAMES:-750}
turn_drives=${FUSION_TURN_DRIVES:-12}
turn_camera_drives=${FUSION_TURN_CAMERA_DRIVES:-6}
turn_camera_frames=${FUSION_TURN_CAMERA_FRAMES:-500}
extra_worlds=${FUSION_EXTRA_WORLDS:-12}
extra_drives=${FUSION_EXTRA_DRIVES:-12}
test_worlds=${FUSION_TEST_WORLDS:-2}
fast_factor=${FUSION_FAST_FACTOR:-1.7}
fast_worlds=${FUSION_FAST_WORLDS:-2}
fast_drives=${FUSION_FAST_DRIVES:-6}
fast_camera_turns=${FUSION_FAST_CAMERA_TURNS:-3}
threads=${FUSION_SIM_THREADS:-2}
scan=${FUSION_SCAN:-layer}
case $scan in
    layer|terrain-free) ;;
    *) echo "$0: FUSION_SCAN: expected layer or terrain-free, found '$scan'" >&2; exit 2 ;;
esac
train_seqs=(00 02 03 05 08 09)
mkdir -p "$root/poses_in" "$root/sim" "$root/cache"

# sim_trajectory DRIVE: `fusion sim`'s trajectory options for one()'s DRIVE, into the caller's traj array.
sim_trajectory() {
    case $1 in
        --frames=*) traj=(--frames "${1#--frames=}") ;;
        --turns=*)  traj=(--frames "${1#--turns=}" --drive turns) ;;
        *)          traj=(--poses "$1") ;;
    esac
}

# one NAME SEQ SEED POSES_FILE|--frames=N|--turns=N CAMERA RINGS: simulate and prep, unless its cache
# exists (--frames: a procedural drive of N frames, --turns: one of the turns style).
one() {
    local name=$1 seq=$2 seed=$3 drive=$4 camera=$5 rings=$6
    [[ $scan == terrain-free ]] && { one_terrain_free "$@"; return 0; }
    [[ -f "$root/cache/$name/meta.json" ]] && return 0
    [[ $camera != none && ${FUSION_SKIP_IMAGES:-0} == 1 ]] && return 0
    local start traj=()
    start=$(date +%s)
    sim_trajectory "$drive"
    rm -rf "$root/sim/$name"
    "$fusion" sim --out "$root/sim/$name" --sequence "$((10#$seq))" --seed "$seed" "${traj[@]}" \
        --rings "$rings" --camera "$camera" --noise 0 --threads "$threads" --quiet > /dev/null
    "$fusion" prep "$root/sim/$name/sequences/$seq" "$root/cache/$name" --threads "$threads" > /dev/null
    echo "$name: $(ls "$root/sim/$name/sequences/$seq/velodyne" | wc -l) frames, seed $seed, camera $camera, $rings rings, $(( $(date +%s) - start )) s"
}

# one_terrain_free NAME SEQ SEED DRIVE CAMERA RINGS (FUSION_SCAN=terrain-free): the cache tf-NAME of a
# one-ring NAME, whose scans are the terrain-free layer: the same world (seed) and trajectory
# simulated with the layer and its two neighbours of the 16-ring layout (--layer-neighbours-only: the
# rings the terrain test reads, with the points 16 rings give them), laser only, and NAME's images
# (which must exist: a part with images is made first without FUSION_SCAN) linked beside them; then
# `fusion prep --scan terrain-free --layer 1`: the middle ring, the laser nearest 0°, is the layer, as
# in every one-ring cache (left to the median elevations, a frame on a grade can take a neighbour,
# which then lacks the ring beside it); the frames whose three rings were not all found (or merged
# into a mixed or cropped one: --unusable-frames empty) take NAME's layer
# (tools/terrain_free_fallback.py), so NAME's cache must exist. The three-ring scans are removed once
# cached (the same command makes them again). Parts of 16 rings are skipped: the Odometer computes
# their terrain-free layers.
one_terrain_free() {
    local name=$1 seq=$2 seed=$3 drive=$4 camera=$5 rings=$6
    local tf="tf-$name" images="$root/sim/$name/sequences/$seq/image_2" start traj=()
    [[ $rings == 1 ]] || return 0
    [[ -f "$root/cache/$tf/meta.json" && ! -f "$root/cache/$tf/.fallback" ]] && return 0
    if [[ ! -f "$root/cache/$name/meta.json" ]]; then
        echo "$0: $root/cache/$name: expected $name's cache (make its part without FUSION_SCAN first), found nothing" >&2
        exit 1
    fi
    [[ $camera != none && ${FUSION_SKIP_IMAGES:-0} == 1 ]] && return 0
    if [[ $camera != none && ! -d $images ]]; then
        echo "$0: $images: expected $name's images (make its part without FUSION_SCAN first), found nothing" >&2
        exit 1
    fi
    start=$(date +%s)
    sim_trajectory "$drive"
    rm -rf "$root/sim/$tf"
    "$fusion" sim --out "$root/sim/$tf" --sequence "$((10#$seq))" --seed "$seed" "${traj[@]}" \
        --rings 16 --layer-neighbours-only --camera none --noise 0 --threads "$threads" --quiet > /dev/null
    [[ $camera == none ]] || ln -s "$images" "$root/sim/$tf/sequences/$seq/image_2"
    "$fusion" prep "$root/sim/$tf/sequences/$seq" "$root/cache/$tf" --scan terrain-free --layer 1 \
        --unusable-frames empty --threads "$threads" > /dev/null
    # The frames whose rings were not all found: NAME's layer (tools/terrain_free_fallback.py). The
    # marker makes an interrupted fallback run again (it changes nothing the second time).
    touch "$root/cache/$tf/.fallback"
    /usr/bin/python3 tools/terrain_free_fallback.py "$root/cache/$tf" "$root/cache/$name" > /dev/null
    rm -f "$root/cache/$tf/.fallback"
    rm -rf "$root/sim/$tf/sequences/$seq/velodyne"
    echo "$tf: $(wc -l < "$root/sim/$tf/poses/$seq.txt") frames, seed $seed, terrain-free layer of 3 of 16 rings$([[ $camera == none ]] || echo ", $name's images"), $(( $(date +%s) - start )) s"
}

# drive_poses NAME SEQ SEED STYLE FRAMES: the poses file of a procedural drive (fusion sim's STYLE),
# written once to poses_in/NAME.txt; prints its path.
drive_poses() {
    local name=$1 seq=$2 seed=$3 style=$4 frames=$5
    local out="$root/poses_in/$name.txt"
    if [[ ! -f "$out" ]]; then
        rm -rf "$root/sim/$name-poses"
        "$fusion" sim --out "$root/sim/$name-poses" --sequence "$seq" --seed "$seed" --frames "$frames" \
            --drive "$style" --count 1 --camera none --rings 1 --quiet > /dev/null
        cp "$root/sim/$name-poses/poses/$seq.txt" "$out.tmp"
        mv "$out.tmp" "$out"
        rm -rf "$root/sim/$name-poses"
    fi
    echo "$out"
}

# faster SRC FACTOR NAME: SRC driven FACTOR times faster, written once to poses_in/NAME.txt; prints its path.
faster() {
    local out="$root/poses_in/$3.txt"
    if [[ ! -f "$out" ]]; then
        /usr/bin/python3 tools/speed_up_trajectory.py "$1" "$2" > "$out.tmp"
        mv "$out.tmp" "$out"
    fi
    echo "$out"
}

# hilly POSES_FILE SEED NAME: the poses given a road relief (tools/add_relief.py, profile seed SEED,
# the steepest grade 7 % over the first 3 km: KITTI 01 averages 3.2 %), made once into poses_in/NAME.txt; prints its path.
hilly() {
    local out="$root/poses_in/$3.txt"
    if [[ ! -f "$out" ]]; then
        PYTHONPATH=tools /usr/bin/python3 tools/add_relief.py "$1" --seed "$2" > "$out.tmp"
        mv "$out.tmp" "$out"
    fi
    echo "$out"
}

# held_out_split NAME SEED FAST_SEED: NAME-NN-wW, 01 07 10 whole in two worlds each (seeds SEED + 100 w
# + NN), and NAME-01-fast-wW, 01 driven 1.5 times faster in two worlds (seeds FAST_SEED + 100 w);
# full-size images, 16 rings, as a user's recording.
held_out_split() {
    local name=$1 seed=$2 fast_seed=$3 s w seg
    for s in 01 07 10; do
        for w in 0 1; do
            one "$name-$s-w$w" "$s" "$((seed + 100 * w + 10#$s))" "$(trajectory "$s")" full 16
        done
    done
    seg=$(faster "$(trajectory 01)" 1.5 "$name-01-fast")
    for w in 0 1; do one "$name-01-fast-w$w" 01 "$((fast_seed + 100 * w))" "$seg" full 16; done
}

# mirrored POSES_FILE NAME: the left-right mirror image of a poses file (tools/mirror_trajectory.py),
# made once into poses_in/NAME.txt; prints its path.
mirrored() {
    local out="$root/poses_in/$2.txt"
    if [[ ! -f "$out" ]]; then
        /usr/bin/python3 tools/mirror_trajectory.py "$1" > "$out.tmp"
        mv "$out.tmp" "$out"
    fi
    echo "$out"
}

trajectory() {  # SEQ -> the KITTI poses file
    local src="$trajectories/$1.txt"
    [[ -f "$src" ]] || { echo "$0: $src: expected a KITTI poses file, found nothing" >&2; exit 1; }
    echo "$src"
}

for part in $parts; do
    case $part in
        laser)
            for s in "${train_seqs[@]}"; do
                for ((w = 0; w < laser_worlds; w++)); do
                    one "laser-$s-w$w" "$s" "$((2000 + 100 * w + 10#$s))" "$(trajectory "$s")" none 1
                done
            done
            for ((d = 0; d < drives; d++)); do
                one "laser-drive-$d" 50 "$((3000 + d))" "--frames=$drive_frames" none 1
            done ;;
        camera)
            for s in "${train_seqs[@]}"; do
                src=$(trajectory "$s")
                n=$(wc -l < "$src")
                for ((k = 0; k < segments; k++)); do   # segments evenly spread along the trajectory
                    first=$(( (n - segment_frames) * k / (segments > 1 ? segments - 1 : 1) ))
                    seg="$root/poses_in/camera-$s-s$k.txt"
                    sed -n "$((first + 1)),$((first + segment_frames))p" "$src" > "$seg"
                    one "camera-$s-s$k" "$s" "$((4000 + 10 * k + 10#$s))" "$seg" network 1
                done
            done
            for d in 0 1; do
                one "camera-drive-$d" 60 "$((4500 + d))" "--frames=$segment_frames" network 1
            done
            for ((d = 0; d < camera_long_drives; d++)); do   # the window of a 2500-frame drive
                seg="$root/poses_in/camera-long-$d.txt"        # with the most frames > 1.85 m
                if [[ ! -f "$seg" ]]; then
                    rm -rf "$root/sim/drive-$d-poses"
                    "$fusion" sim --out "$root/sim/drive-$d-poses" --sequence 61 --seed "$((4600 + d))" \
                        --frames 2500 --count 1 --camera none --rings 1 --quiet > /dev/null
                    /usr/bin/python3 tools/drive_window.py "$root/sim/drive-$d-poses/poses/61.txt" \
                        "$camera_long_frames" > "$seg.tmp"
                    mv "$seg.tmp" "$seg"
                    rm -rf "$root/sim/drive-$d-poses"
                fi
                one "camera-long-$d" 61 "$((4600 + d))" "$seg" network 1
            done ;;
        mirrored)
            for s in "${train_seqs[@]}"; do
                src="$root/poses_in/mirrored-$s.txt"
                [[ -f "$src" ]] || { /usr/bin/python3 tools/mirror_trajectory.py "$(trajectory "$s")" > "$src.tmp"; mv "$src.tmp" "$src"; }
                for ((w = 0; w < laser_worlds; w++)); do
                    one "mirrored-laser-$s-w$w" "$s" "$((6000 + 100 * w + 10#$s))" "$src" none 1
                done
            done
            for ((d = 0; d < drives; d++)); do   # the procedural drives turn more one way than the other
                src="$root/sim/laser-drive-$d/poses/50.txt"
                [[ -f "$src" ]] || { echo "$0: $src: expected the laser part's drive (run the laser part first), found nothing" >&2; exit 1; }
                mirrored="$root/poses_in/mirrored-laser-drive-$d.txt"
                [[ -f "$mirrored" ]] || { /usr/bin/python3 tools/mirror_trajectory.py "$src" > "$mirrored.tmp"; mv "$mirrored.tmp" "$mirrored"; }
                one "mirrored-laser-drive-$d" 50 "$((6700 + d))" "$mirrored" none 1
            done
            for s in "${train_seqs[@]}"; do
                for ((k = 0; k < segments; k++)); do
                    seg="$root/poses_in/camera-$s-s$k.txt"
                    [[ -f "$seg" ]] || { echo "$0: $seg: expected the camera part's segment (run the camera part first), found nothing" >&2; exit 1; }
                    mirrored="$root/poses_in/mirrored-camera-$s-s$k.txt"
                    [[ -f "$mirrored" ]] || { /usr/bin/python3 tools/mirror_trajectory.py "$seg" > "$mirrored.tmp"; mv "$mirrored.tmp" "$mirrored"; }
                    one "mirrored-camera-$s-s$k" "$s" "$((6500 + 10 * k + 10#$s))" "$mirrored" network 1
                done
            done
            for ((d = 0; d < camera_long_drives; d++)); do
                seg="$root/poses_in/camera-long-$d.txt"
                [[ -f "$seg" ]] || { echo "$0: $seg: expected the camera part's window (run the camera part first), found nothing" >&2; exit 1; }
                mirrored="$root/poses_in/mirrored-camera-long-$d.txt"
                [[ -f "$mirrored" ]] || { /usr/bin/python3 tools/mirror_trajectory.py "$seg" > "$mirrored.tmp"; mv "$mirrored.tmp" "$mirrored"; }
                one "mirrored-camera-long-$d" 61 "$((6600 + d))" "$mirrored" network 1
            done ;;
        turns)
            for ((d = 0; d < turn_drives; d++)); do
                one "turns-laser-$d" 52 "$((3100 + d))" "--turns=$drive_frames" none 1
            done
            for ((d = 0; d < turn_camera_drives; d++)); do
                one "turns-camera-$d" 62 "$((4700 + d))" "--turns=$turn_camera_frames" network 1
            done ;;
        worlds)
            for s in "${train_seqs[@]}"; do
                for ((w = 0; w < extra_worlds; w++)); do
                    one "worlds-laser-$s-w$w" "$s" "$((10000 + 100 * w + 10#$s))" "$(trajectory "$s")" none 1
                done
            done
            for ((d = 0; d < extra_drives; d++)); do
                one "worlds-drive-$d" 53 "$((11500 + d))" "--frames=$drive_frames" none 1
                one "worlds-turns-$d" 54 "$((11600 + d))" "--turns=$drive_frames" none 1
            done ;;
        fast)
            for s in "${train_seqs[@]}"; do
                src=$(faster "$(trajectory "$s")" "$fast_factor" "fast-$s")
                for ((w = 0; w < fast_worlds; w++)); do
                    one "fast-laser-$s-w$w" "$s" "$((14000 + 100 * w + 10#$s))" "$src" none 1
                done
            done
            for ((d = 0; d < fast_drives; d++)); do
                src=$(faster "$(drive_poses "fast-drive-$d-poses" 55 "$((14600 + d))" mixed "$drive_frames")" 1.5 "fast-drive-$d")
                one "fast-drive-$d" 55 "$((14600 + d))" "$src" none 1
                src=$(faster "$(drive_poses "fast-turns-$d-poses" 56 "$((14700 + d))" turns "$drive_frames")" 1.5 "fast-turns-$d")
                one "fast-turns-$d" 56 "$((14700 + d))" "$src" none 1
            done
            for ((d = 0; d < camera_long_drives; d++)); do
                seg="$root/poses_in/camera-long-$d.txt"
                [[ -f "$seg" ]] || { echo "$0: $seg: expected the camera part's window (run the camera part first), found nothing" >&2; exit 1; }
                one "fast-camera-long-$d" 61 "$((14800 + d))" "$(faster "$seg" 1.5 "fast-camera-long-$d")" network 1
            done
            for ((d = 0; d < fast_camera_turns; d++)); do
                src=$(faster "$(drive_poses "fast-camera-turns-$d-poses" 62 "$((14900 + d))" turns "$turn_camera_frames")" 1.5 "fast-camera-turns-$d")
                one "fast-camera-turns-$d" 62 "$((14900 + d))" "$src" network 1
            done
            # The mirror images (the turn balance), laser-only ones first.
            for s in "${train_seqs[@]}"; do
                src=$(mirrored "$root/poses_in/fast-$s.txt" "fast-mirrored-$s")
                for ((w = 0; w < fast_worlds; w++)); do
                    one "fast-mirrored-laser-$s-w$w" "$s" "$((15000 + 100 * w + 10#$s))" "$src" none 1
                done
            done
            for ((d = 0; d < fast_drives; d++)); do
                one "fast-mirrored-drive-$d" 55 "$((15600 + d))" "$(mirrored "$root/poses_in/fast-drive-$d.txt" "fast-mirrored-drive-$d")" none 1
                one "fast-mirrored-turns-$d" 56 "$((15700 + d))" "$(mirrored "$root/poses_in/fast-turns-$d.txt" "fast-mirrored-turns-$d")" none 1
            done
            for ((d = 0; d < camera_long_drives; d++)); do
                [[ -f "$root/poses_in/fast-camera-long-$d.txt" ]] || continue   # made above unless images are skipped
                one "fast-mirrored-camera-long-$d" 61 "$((15800 + d))" \
                    "$(mirrored "$root/poses_in/fast-camera-long-$d.txt" "fast-mirrored-camera-long-$d")" network 1
            done
            for ((d = 0; d < fast_camera_turns; d++)); do
                one "fast-mirrored-camera-turns-$d" 62 "$((15900 + d))" \
                    "$(mirrored "$root/poses_in/fast-camera-turns-$d.txt" "fast-mirrored-camera-turns-$d")" network 1
            done ;;
        val)
            for s in 04 06; do one "val-$s" "$s" "$((5000 + 10#$s))" "$(trajectory "$s")" network 1; done
            one "val-drive" 70 5100 "--frames=1000" network 1
            # val-highway: the 750-frame window with the most frames above 1.85 m of a 2500-frame
            # procedural drive (poses seed 5200, world seed 5201), as the camera-long windows; this
            # drive has no highway stretch, so the window stays at city speeds (at most 1.02 m/frame).
            seg="$root/poses_in/val-highway.txt"
            if [[ ! -f "$seg" ]]; then
                rm -rf "$root/sim/val-highway-poses"
                "$fusion" sim --out "$root/sim/val-highway-poses" --sequence 71 --seed 5200 \
                    --frames 2500 --count 1 --camera none --rings 1 --quiet > /dev/null
                /usr/bin/python3 tools/drive_window.py "$root/sim/val-highway-poses/poses/71.txt" \
                    "$camera_long_frames" > "$seg.tmp"
                mv "$seg.tmp" "$seg"
                rm -rf "$root/sim/val-highway-poses"
            fi
            one "val-highway" 71 5201 "$seg" network 1
            # val-04-fast-wW: KITTI 04 driven 1.65 times faster (tools/speed_up_trajectory.py, 2.40
            # m/frame on average, at most 2.69): 01's speeds on a real road's grades (the procedural
            # highway is flat, 01 descends 66 m), highway scenes, two worlds (seeds 5304 + 100 w).
            seg=$(faster "$(trajectory 04)" 1.65 val-04-fast)
            for w in 0 1; do one "val-04-fast-w$w" 04 "$((5304 + 100 * w))" "$seg" network 1; done
            # val-04-faster-wW: 04 driven 2.4 times faster (3.5 m/frame on average, at most 3.9), beyond
            # the paper's 2.7 m head and inside the wide heads' 4 m (seeds 5504 + 100 w); val-turns: a
            # 500-frame drive of the turns style (seed 5600), the sharp turns of the wide rotation head.
            seg=$(faster "$(trajectory 04)" 2.4 val-04-faster)
            for w in 0 1; do one "val-04-faster-w$w" 04 "$((5504 + 100 * w))" "$seg" network 1; done
            one "val-turns" 72 5600 "--turns=500" network 1
            # val-relief-wW: the highway's relief at speed. The 750-frame window with the most fast
            # frames of a 2500-frame procedural drive (poses seed 5802: 1187 frames above 1.85 m),
            # driven 1.5 times faster (up to 4.0 m/frame) and given a relief (tools/add_relief.py,
            # profile seed 5810, the steepest grade 7 %), in two worlds (seeds 5820 + 100 w).
            seg="$root/poses_in/val-relief-window.txt"
            if [[ ! -f "$seg" ]]; then
                /usr/bin/python3 tools/drive_window.py "$(drive_poses val-relief-poses 73 5802 mixed 2500)" \
                    "$camera_long_frames" > "$seg.tmp"
                mv "$seg.tmp" "$seg"
            fi
            seg=$(hilly "$(faster "$seg" 1.5 val-relief-fast)" 5810 val-relief)
            for w in 0 1; do one "val-relief-w$w" 73 "$((5820 + 100 * w))" "$seg" network 1; done ;;
        relief)
            # The highway's relief at speed, for the extended heads: relief-laser-D, FUSION_DRIVES (6)
            # procedural drives of FUSION_DRIVE_FRAMES (poses seeds 17000 + D) driven 1.5 times
            # faster and given a relief (tools/add_relief.py, profile seeds 17100 + D), laser only,
            # 1 ring (world seeds 17200 + D); relief-camera-D, the fast part's camera-long windows
            # (after it: its poses_in files) given a relief (profile seeds 17300 + D), images at
            # network size (world seeds 17400 + D).
            for ((d = 0; d < drives; d++)); do
                src=$(faster "$(drive_poses "relief-drive-$d-poses" 57 "$((17000 + d))" mixed "$drive_frames")" 1.5 "relief-drive-$d-fast")
                one "relief-laser-$d" 57 "$((17200 + d))" "$(hilly "$src" "$((17100 + d))" "relief-drive-$d")" none 1
            done
            for ((d = 0; d < camera_long_drives; d++)); do
                src="$root/poses_in/fast-camera-long-$d.txt"
                [[ -f "$src" ]] || { echo "$0: $src: expected the fast part's camera window (run the camera and fast parts first), found nothing" >&2; exit 1; }
                one "relief-camera-$d" 63 "$((17400 + d))" "$(hilly "$src" "$((17300 + d))" "relief-camera-$d")" network 1
            done ;;
        val16)
            # The validation worlds again with 16 rings (same seeds: the same worlds and, in most
            # frames, the same layer nearest 0°, so the same network outputs), for what reads the
            # rings beside the layer. After the val part (its poses_in files).
            for s in 04 06; do one "val16-$s" "$s" "$((5000 + 10#$s))" "$(trajectory "$s")" network 16; done
            one "val16-drive" 70 5100 "--frames=1000" network 16
            [[ -f "$root/poses_in/val-highway.txt" && -f "$root/poses_in/val-04-fast.txt" ]] ||
                { echo "$0: val16: expected the val part's poses_in files under $root, found none: run the val part first" >&2; exit 1; }
            one "val16-highway" 71 5201 "$root/poses_in/val-highway.txt" network 16
            for w in 0 1; do one "val16-04-fast-w$w" 04 "$((5304 + 100 * w))" "$root/poses_in/val-04-fast.txt" network 16; done
            # The edge and relief worlds too, for the refinement's terrain test (it reads the rings
            # beside the layer): 04 at 2.4x, the turns drive and the relief windows.
            [[ -f "$root/poses_in/val-04-faster.txt" && -f "$root/poses_in/val-relief.txt" ]] ||
                { echo "$0: val16: expected the val part's val-04-faster and val-relief poses under $root/poses_in, found none: run the val part first" >&2; exit 1; }
            for w in 0 1; do one "val16-04-faster-w$w" 04 "$((5504 + 100 * w))" "$root/poses_in/val-04-faster.txt" network 16; done
            one "val16-turns" 72 5600 "--turns=500" network 16
            for w in 0 1; do one "val16-relief-w$w" 73 "$((5820 + 100 * w))" "$root/poses_in/val-relief.txt" network 16; done ;;
        valturns)
            for w in 1 2 3 4; do one "val16-turns-w$w" 72 "$((25600 + 100 * w))" "--turns=500" network 16; done ;;
        gap)
            for s in 00 05; do one "gap-$s" "$s" "$((9000 + 10#$s))" "$(trajectory "$s")" none 1; done ;;
        test)
            for s in 01 07 10; do
                for ((w = 0; w < test_worlds; w++)); do
                    one "test-$s-w$w" "$s" "$((7000 + 100 * w + 10#$s))" "$(trajectory "$s")" full 16
                done
            done ;;
        holdout) held_out_split holdout 13000 13501 ;;
        fresh) held_out_split fresh 16000 16501 ;;
        blind) held_out_split blind 18000 18501 ;;
        sealed) held_out_split sealed 19000 19501 ;;
        unseen) held_out_split unseen 20000 20501 ;;
        untouched) held_out_split untouched 21000 21501 ;;
        pristine) held_out_split pristine 22000 22501 ;;
        unopened) held_out_split unopened 23000 23501 ;;
        unvisited) held_out_split unvisited 24000 24501 ;;
        *) echo "$0: FUSION_DATA_PARTS: expected laser, camera, mirrored, turns, fast, worlds, val, val16, valturns, relief, gap, test, holdout, fresh, blind, sealed, unseen, untouched, pristine, unopened or unvisited, found '$part'" >&2; exit 2 ;;
    esac
done
echo "disk: $(du -sh "$root/sim" | cut -f1) sequences, $(du -sh "$root/cache" | cut -f1) caches under $root"
