#!/usr/bin/env bash
# The standstill (OdometerConfig::standstill, docs/embedding.md "Standstill"): the Odometer's default
# (the fusion model, both fallbacks, ICP refinement, the cross-check) with the standstill off and on,
# on the validation worlds of tools/make_kitti_split.sh's val part and on the worlds of any of its
# test, holdout, fresh, blind, sealed, unseen, untouched and pristine parts under DATA_ROOT. Each run's drift, the distance integrated
# over the standing frames, the ±2σ coverage and the confidence of its wrong frames by
# tools/edge_report.py, summed per group by experiments/widening_coverage.py into
# OUT_ROOT/standstill_study.json.
#   OUT_ROOT/standstill-<off|on>/<split>/<name>/   `fusion run` outputs
# On 2 cores: about 10 s a validation world and setting, a minute for a full KITTI one.
# Usage: experiments/standstill_study.sh DATA_ROOT OUT_ROOT
#   FUSION_STANDSTILL_SPLITS: which of validation test holdout fresh blind sealed unseen untouched pristine to run (default: validation)
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=experiments/spread_study.sh
source "$repo/experiments/spread_study.sh"
study_begin "$@"
splits=${FUSION_STANDSTILL_SPLITS:-validation}
# shellcheck disable=SC2086
study_worlds $splits
study_runs standstill-off --standstill off
study_runs standstill-on
for setting in off on; do study_edges "standstill-$setting" "edges_standstill_$setting.json"; done
command="FUSION_STANDSTILL_SPLITS=\"$splits\" experiments/standstill_study.sh DATA_ROOT OUT_ROOT"
PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/experiments/widening_coverage.py" edges_standstill_off.json \
    edges_standstill_on.json --widening "the standstill" --changes-motion --command "$command" --json standstill_study.json
