# Sourced by the studies of the Odometer's options (experiments/contested_spreads.sh,
# cross_check_spreads.sh, standstill_study.sh), with repo set to the repository: their arguments,
# the worlds they run and the runs themselves.
#   study_begin DATA_ROOT OUT_ROOT  checks the two arguments; sets data, root, f (the fusion tool,
#                                   FUSION_BIN) and w (the weights folder); makes OUT_ROOT the
#                                   current folder
#   study_worlds SPLIT...           sets worlds=(SPLIT/NAME ...): validation (the val part's worlds),
#                                   validation16 (the same with 16 rings: the val16 part's)
#                                   or test, holdout, fresh, blind, sealed, unseen, untouched, pristine, unopened, unvisited (every SPLIT-*-wW under $data/sim)
#   study_runs DIR [OPTION...]      the Odometer's default (the fusion model, both fallbacks) with
#                                   these options on every world, into DIR/SPLIT/NAME (unless done)
#   study_same_poses DIR_A DIR_B    fails unless every world's poses are the same in both
#   study_edges DIR OUT_JSON        tools/edge_report.py over every world's run in DIR

study_begin() {
    if [[ $# -ne 2 ]]; then
        echo "usage: $0 DATA_ROOT OUT_ROOT   (DATA_ROOT as given to tools/make_kitti_split.sh)" >&2
        exit 2
    fi
    data=$(realpath -m -- "$1")
    root=$(realpath -m -- "$2")
    f=$(realpath -m -- "${FUSION_BIN:-$repo/build/tools/fusion}")
    w=$repo/weights
    mkdir -p "$root"
    cd "$root"
}

study_worlds() {
    local split v d
    worlds=()
    for split in "$@"; do
        case $split in
            validation)
                for v in val-04 val-06 val-drive val-highway val-04-fast-w0 val-04-fast-w1 val-04-faster-w0 \
                         val-04-faster-w1 val-turns val-relief-w0 val-relief-w1; do
                    [[ -d $data/sim/$v ]] && worlds+=("validation/$v")
                done ;;
            validation16)
                for v in val16-04 val16-06 val16-drive val16-highway val16-04-fast-w0 val16-04-fast-w1 val16-04-faster-w0 \
                         val16-04-faster-w1 val16-turns val16-relief-w0 val16-relief-w1; do
                    [[ -d $data/sim/$v ]] && worlds+=("validation16/$v")
                done ;;
            test|holdout|fresh|blind|sealed|unseen|untouched|pristine|unopened|unvisited)
                for d in "$data"/sim/"$split"-*-w?; do [[ -d $d ]] && worlds+=("$split/$(basename "$d")"); done ;;
            *) echo "$0: expected the splits validation, validation16, test, holdout, fresh, blind, sealed, unseen, untouched, pristine, unopened or unvisited, found '$split'" >&2; exit 2 ;;
        esac
    done
    [[ ${#worlds[@]} -gt 0 ]] ||
        { echo "$0: $data/sim: expected the worlds of $* (tools/make_kitti_split.sh), found none" >&2; exit 1; }
}

study_runs() {
    local dir=$1 x run seq
    shift
    for x in "${worlds[@]}"; do
        run=$dir/$x
        [[ -f $run/summary.json ]] && continue
        seq=$(echo "$data/sim/${x#*/}/sequences/"*)
        mkdir -p "$(dirname "$run")"
        "$f" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" "$@" \
            --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" > "$run.log" 2>&1 ||
            { cat "$run.log"; exit 1; }
    done
}

study_same_poses() {
    local x
    for x in "${worlds[@]}"; do
        cmp -s "$1/$x/poses.txt" "$2/$x/poses.txt" ||
            { echo "$0: $x: expected the same poses in $1 and $2, found them different" >&2; exit 1; }
    done
}

study_edges() {
    (cd "$1" && PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/tools/edge_report.py" "${worlds[@]}" \
        --json "$root/$2" > /dev/null)
}
