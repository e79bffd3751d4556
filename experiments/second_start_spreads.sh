#!/usr/bin/env bash
# ICP's second start (SpreadCalibration::icp_second_start_share): the Odometer's default with the
# share at 0 and at 0.5 on the worlds of FUSION_SECOND_START_SPLITS (default: validation; the
# splits of experiments/spread_study.sh); the ±2σ coverage and the confidence's ranking of the
# wrong frames per group by tools/edge_report.py and experiments/contested_coverage.py, printed.
# The share changes no motion: the script checks that both runs wrote the same poses.
#   OUT_ROOT/start-<S>/<split>/<name>/   `fusion run` outputs
# Usage: experiments/second_start_spreads.sh DATA_ROOT OUT_ROOT
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: $0 DATA_ROOT OUT_ROOT   (DATA_ROOT as given to tools/make_kitti_split.sh)" >&2
    exit 2
fi
data=$(realpath -m -- "$1")
root=$(realpath -m -- "$2")
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
f=$(realpath -m -- "${FUSION_BIN:-$repo/build/tools/fusion}")
w=$repo/weights
mkdir -p "$root"
cd "$root"
# shellcheck source=experiments/spread_study.sh
source "$repo/experiments/spread_study.sh"
# shellcheck disable=SC2086
study_worlds ${FUSION_SECOND_START_SPLITS:-validation}
study_runs start-0 --icp-second-start-share 0
study_runs start-0.5
for s in 0 0.5; do
    (cd "start-$s" && PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/tools/edge_report.py" "${worlds[@]}" \
        --json "$root/edges_start_$s.json" > /dev/null)
done
study_same_poses start-0 start-0.5
PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/experiments/contested_coverage.py" edges_start_0.json edges_start_0.5.json \
    --widening "ICP's second start, share 0.5"
