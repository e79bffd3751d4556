# Sourced by the measurement scripts (edges_development.sh, layer_bins_study.sh,
# spread_calibration.sh): their two arguments, the tools they call, and the KITTI trajectories
# they need. After `measurement_env "$@" SEQ...`:
#   trajectories, root   the two arguments, absolute (root is created and becomes the working folder)
#   repo, f, w           the repository, the `fusion` binary (FUSION_BIN, else build/tools/fusion), weights/
#   py SCRIPT ARGS...    experiments/SCRIPT (else tools/SCRIPT) under /usr/bin/python3 with tools/ on the path
measurement_env() {
    if [[ $# -lt 2 ]]; then
        echo "usage: $0 KITTI_TRAJECTORIES_DIR OUT_ROOT   (e.g. path/to/kitti/poses measure)" >&2
        exit 2
    fi
    trajectories=$(realpath -m -- "$1")
    root=$(realpath -m -- "$2")
    shift 2
    repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
    f=$(realpath -m -- "${FUSION_BIN:-$repo/build/tools/fusion}")
    w=$repo/weights
    local s
    for s in "$@"; do
        [[ -f "$trajectories/$s.txt" ]] || { echo "$0: $trajectories/$s.txt: expected a KITTI poses file, found nothing" >&2; exit 1; }
    done
    mkdir -p "$root"
    cd "$root"
}
py() {  # experiments/SCRIPT, else tools/SCRIPT
    local script=$repo/experiments/$1
    [[ -f $script ]] || script=$repo/tools/$1
    PYTHONPATH="$repo/tools" /usr/bin/python3 "$script" "${@:2}"
}
