#!/usr/bin/env bash
# The terrain check's spreads (OdometerConfig::terrain_check, SpreadCalibration::terrain_check_share,
# docs/embedding.md): the Odometer's default (the fusion model, both fallbacks, ICP refinement, the
# contested frames' share, the cross-check) with the networks and the refinement on the layers
# (--network-scan layer --refine-scan layer: the default when the check was chosen, so that every
# pair is checked) without and with the terrain check, on
# the 16-ring validation worlds of tools/make_kitti_split.sh's val16 part (the check needs the rings
# beside the layer) and on the worlds of any of its test, holdout, fresh, blind, sealed, unseen, untouched and pristine parts
# under DATA_ROOT. Each run's ±2σ coverage and the confidence of its wrong frames by
# tools/edge_report.py, summed per group by experiments/widening_coverage.py into
# OUT_ROOT/terrain_check_spreads.json. The check changes no motion: the script checks that the runs
# of a world wrote the same poses.
#   OUT_ROOT/terrain-<off|on>/<split>/<name>/   `fusion run` outputs
# On 2 cores: about 20 s a validation world and setting, a minute or two for a full KITTI one.
# Usage: experiments/terrain_check_spreads.sh DATA_ROOT OUT_ROOT
#   FUSION_TERRAIN_SPLITS: which of validation16 test holdout fresh blind sealed unseen untouched pristine to run (default: validation16)
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=experiments/spread_study.sh
source "$repo/experiments/spread_study.sh"
study_begin "$@"
splits=${FUSION_TERRAIN_SPLITS:-validation16}
# shellcheck disable=SC2086
study_worlds $splits
study_runs terrain-off --network-scan layer --refine-scan layer --terrain-check off
study_runs terrain-on --network-scan layer --refine-scan layer --terrain-check on
for setting in off on; do study_edges "terrain-$setting" "edges_terrain_$setting.json"; done
study_same_poses terrain-off terrain-on
command="FUSION_TERRAIN_SPLITS=\"$splits\" experiments/terrain_check_spreads.sh DATA_ROOT OUT_ROOT"
PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/experiments/widening_coverage.py" edges_terrain_off.json edges_terrain_on.json \
    --widening "the terrain check (share 0.5)" --command "$command" --json terrain_check_spreads.json
