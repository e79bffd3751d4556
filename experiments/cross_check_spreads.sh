#!/usr/bin/env bash
# The cross-check's spreads (OdometerConfig::cross_check, SpreadCalibration::cross_check_*_share,
# docs/embedding.md): the Odometer's default (the fusion model, both fallbacks, ICP refinement, the
# contested frames' share), the laser model reading every fusion frame, with three pairs of shares
# (translation, rotation): none (0,0: its motion recorded, the spreads not widened), the default
# (0,0.5) and both (0.5,0.5); on the validation worlds of tools/make_kitti_split.sh's val part and
# on the worlds of any of its test, holdout, fresh, blind, sealed, unseen, untouched and pristine parts under DATA_ROOT. Each run's ±2σ
# coverage and the confidence of its wrong frames by tools/edge_report.py, summed per group by
# experiments/widening_coverage.py: none against the default into OUT_ROOT/cross_check_spreads.json,
# none against both into OUT_ROOT/cross_check_spreads_both.json. The shares change no motion: the
# script checks that the runs of a world wrote the same poses.
#   OUT_ROOT/cross-<none|default|both>/<split>/<name>/   `fusion run` outputs
# On 2 cores: about 10 s a validation world and setting, a minute for a full KITTI one.
# Usage: experiments/cross_check_spreads.sh DATA_ROOT OUT_ROOT
#   FUSION_CROSS_SPLITS: which of validation test holdout fresh blind sealed unseen untouched pristine to run (default: validation)
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=experiments/spread_study.sh
source "$repo/experiments/spread_study.sh"
study_begin "$@"
splits=${FUSION_CROSS_SPLITS:-validation}
# shellcheck disable=SC2086
study_worlds $splits
study_runs cross-none --cross-check-shares 0,0
study_runs cross-default
study_runs cross-both --cross-check-shares 0.5,0.5
for setting in none default both; do study_edges "cross-$setting" "edges_cross_$setting.json"; done
study_same_poses cross-none cross-default
study_same_poses cross-none cross-both
command="FUSION_CROSS_SPLITS=\"$splits\" experiments/cross_check_spreads.sh DATA_ROOT OUT_ROOT"
PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/experiments/widening_coverage.py" edges_cross_none.json edges_cross_default.json \
    --widening "the cross-check (rotation share 0.5)" --command "$command" --json cross_check_spreads.json
PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/experiments/widening_coverage.py" edges_cross_none.json edges_cross_both.json \
    --widening "the cross-check, both shares 0.5" --command "$command" --json cross_check_spreads_both.json
