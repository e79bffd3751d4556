# Sourced by tools/train_shipped.sh, tools/train_wide.sh and tools/train_extended.sh:
#   caches PATTERN        the cache folders of tools/make_kitti_split.sh under "$data"/cache matching
#                         PATTERN, or the script stops (SIGTERM, status 143) naming the pattern when
#                         there are none;
#   export_model KIND CHECKPOINT OUT_DIR
#                         the shipped files' export (tools/export_weights.py): OUT_DIR/fusion-v1-KIND.fwt
#                         in f16 with its translation prior, golden frames from test-07-w0
#                         (OUT_DIR/fusion-v1-KIND_golden.bin) and, for a model with a camera, the int8
#                         calibration on 64 pairs spread over five training caches (town, a drive,
#                         highway, turns; their tf- caches when calibration_prefix=tf-, for a
#                         model of the terrain-free layer). Needs $py and $data.
caches() {
    local found=("$data"/cache/$1)
    if [[ ! -f "${found[0]}/meta.json" ]]; then
        echo "$0: $data/cache/$1: expected caches of tools/make_kitti_split.sh, found none" >&2
        # Called inside $(...), where exit would only leave the subshell (and a list of several
        # substitutions takes the status of the last one): stop the script itself.
        kill -s TERM $$
        exit 1
    fi
    echo "${found[@]}"
}

export_model() {
    local kind=$1 checkpoint=$2 out=$3 calibrate=()
    local p=${calibration_prefix:-}
    [[ $kind != laser ]] && calibrate=(--calibrate $(caches "${p}camera-00-s0") $(caches "${p}camera-05-s1")
        $(caches "${p}camera-drive-0") $(caches "${p}camera-long-0") $(caches "${p}turns-camera-0"))
    mkdir -p "$out"
    $py tools/export_weights.py "$checkpoint" "$out/fusion-v1-$kind.fwt" --dtype f16 "${calibrate[@]}" \
        --translation-prior \
        --golden "$out/fusion-v1-${kind}_golden.bin" --golden-cases 2 --golden-cache "$data/cache/test-07-w0"
}
