#!/usr/bin/env bash
# Contested frames' spreads (SpreadCalibration::contested_share, docs/embedding.md): the Odometer's
# default (the fusion model, both fallbacks, ICP refinement; the cross-check off, which came
# after) with the share at 0 (the calibrated spreads alone) and at its default 0.5, on the
# validation worlds of tools/make_kitti_split.sh's val part and on the development worlds of its
# test, holdout and fresh parts (those under DATA_ROOT); each run's ±2σ coverage and the
# confidence of its wrong frames by tools/edge_report.py, summed per group by
# experiments/widening_coverage.py into OUT_ROOT/contested_spreads.json. The share changes no
# motion: the script checks that both runs of a world wrote the same poses.
#   OUT_ROOT/share-<S>/<split>/<name>/   `fusion run` outputs
# On 2 cores: about 10 s a world and share (31 worlds with every part).
# Usage: experiments/contested_spreads.sh DATA_ROOT OUT_ROOT
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=experiments/spread_study.sh
source "$repo/experiments/spread_study.sh"
study_begin "$@"
study_worlds validation test holdout fresh
for share in 0 0.5; do
    # The cross-check came after this study: off, so that its figures are the contested share's alone.
    study_runs "share-$share" --contested-share "$share" --cross-check off
    study_edges "share-$share" "edges_share_$share.json"
done
study_same_poses share-0 share-0.5
PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/experiments/widening_coverage.py" edges_share_0.json edges_share_0.5.json \
    --command "experiments/contested_spreads.sh DATA_ROOT OUT_ROOT" --json contested_spreads.json
