#!/usr/bin/env bash
# Model selection by drift: the models of a weights folder on the validation worlds of
# tools/make_kitti_split.sh (val-04, val-06, val-drive: trajectories and worlds that are neither
# training nor test), scored by `fusion eval` like the test table, with the signed heading and
# distance biases that integration turns into drift (tools/validation_table.py). The test sequences
# are never read here: this is what decides between two candidate weight sets before the test runs.
#   OUT/<model>/<name>/   `fusion run` outputs      OUT/eval_<model>.json   `fusion eval --json`
# Usage: tools/evaluate_validation.sh WEIGHTS_DIR DATA_ROOT OUT
#   WEIGHTS_DIR holds fusion-v1-{fusion,laser,camera}.fwt (train_shipped.sh writes them to RUNS_DIR)
#   FUSION_VAL_MODELS (fusion laser camera icp; fusion_unrefined and laser_unrefined: --refine none,
#   the networks' own motion without the Odometer's ICP refinement;
#   fusion_any_layer and laser_any_layer: --min-laser-bins 1; icp_gated: the gated baseline, --icp-gate;
#   fusion, laser, fusion_unrefined and laser_unrefined read the terrain-free layers where there is
#   terrain, the default (--network-scan and --refine-scan where-terrain); fusion_layer,
#   fusion_unrefined_layer and laser_unrefined_layer read the layer (--network-scan layer, and
#   --refine-scan layer: the default before);
#   fusion_terrain_free, laser_terrain_free, icp_terrain_free, icp_gated_terrain_free: the networks on the
#   layer and the refinement or ICP on the terrain-free layer, --network-scan layer, --refine-scan / --icp-scan
#   terrain-free; fusion_where_terrain: the same with --refine-scan where-terrain; fusion_reads_terrain_free, fusion_reads_where_terrain: the
#   networks and the refinement on the terrain-free layers, everywhere or where there is terrain
#   (--network-scan and --refine-scan terrain-free or where-terrain), and the networks alone so:
#   fusion_unrefined_reads_*, laser_unrefined_reads_*)  FUSION_VAL_NAMES (val-04 val-06 val-drive: the
#   sequences, any names of make_kitti_split.sh; e.g. "laser-05-w0 gap-05 gap-00" measures a laser
#   model's world-generalisation gap, a training world against new worlds of training trajectories)
set -euo pipefail
if [[ $# -ne 3 ]]; then
    echo "usage: $0 WEIGHTS_DIR DATA_ROOT OUT   (e.g. RUNS_DIR data out/validation)" >&2
    exit 2
fi
w=$(realpath -m -- "$1")       # paths are the caller's, resolved before the cd below
data=$(realpath -m -- "$2")
out=$(realpath -m -- "$3")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
fusion=${FUSION_BIN:-build/tools/fusion}
models=(${FUSION_VAL_MODELS:-fusion laser camera icp})
names=(${FUSION_VAL_NAMES:-val-04 val-06 val-drive})
mkdir -p "$out"
for m in "${models[@]}"; do
    pairs=()
    for name in "${names[@]}"; do
        seq=$(echo "$data/sim/$name/sequences/"*)
        [[ -d "$seq" ]] || { echo "$0: $data/sim/$name/sequences: expected a sequence of tools/make_kitti_split.sh, found nothing" >&2; exit 1; }
        run="$out/$m/$name"
        mkdir -p "$out/$m"
        case $m in
            fusion)       "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" \
                              --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            fusion_unrefined) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --refine none \
                              --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            laser|camera) "$fusion" run "$w/fusion-v1-$m.fwt" "$seq" --out "$run" ;;
            laser_unrefined) "$fusion" run "$w/fusion-v1-laser.fwt" "$seq" --out "$run" --refine none ;;
            fusion_any_layer) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --min-laser-bins 1 \
                              --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            laser_any_layer) "$fusion" run "$w/fusion-v1-laser.fwt" "$seq" --out "$run" --min-laser-bins 1 ;;
            icp)          "$fusion" run icp "$seq" --out "$run" ;;
            icp_gated)    "$fusion" run icp "$seq" --out "$run" --icp-gate ;;
            fusion_layer) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --network-scan layer --refine-scan layer \
                              --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            fusion_unrefined_layer) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --refine none --network-scan layer \
                              --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            laser_unrefined_layer) "$fusion" run "$w/fusion-v1-laser.fwt" "$seq" --out "$run" --refine none --network-scan layer ;;
            fusion_terrain_free) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --network-scan layer --refine-scan terrain-free \
                              --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            laser_terrain_free) "$fusion" run "$w/fusion-v1-laser.fwt" "$seq" --out "$run" --network-scan layer --refine-scan terrain-free ;;
            fusion_where_terrain) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --network-scan layer --refine-scan where-terrain \
                              --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            fusion_reads_terrain_free|fusion_reads_where_terrain)
                          scan=${m#fusion_reads_}; scan=${scan//_/-}
                          "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --network-scan "$scan" --refine-scan "$scan" \
                              --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            fusion_unrefined_reads_terrain_free|fusion_unrefined_reads_where_terrain)
                          scan=${m#fusion_unrefined_reads_}; scan=${scan//_/-}
                          "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --refine none --network-scan "$scan" \
                              --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            laser_unrefined_reads_terrain_free|laser_unrefined_reads_where_terrain)
                          scan=${m#laser_unrefined_reads_}; scan=${scan//_/-}
                          "$fusion" run "$w/fusion-v1-laser.fwt" "$seq" --out "$run" --refine none --network-scan "$scan" ;;
            icp_terrain_free) "$fusion" run icp "$seq" --out "$run" --icp-scan terrain-free ;;
            icp_gated_terrain_free) "$fusion" run icp "$seq" --out "$run" --icp-gate --icp-scan terrain-free ;;
            *) echo "$0: FUSION_VAL_MODELS: expected fusion, fusion_unrefined, laser, laser_unrefined, fusion_layer, fusion_unrefined_layer, laser_unrefined_layer, fusion_any_layer, laser_any_layer, camera, icp, icp_gated, fusion_terrain_free, laser_terrain_free, fusion_where_terrain, fusion_reads_terrain_free, fusion_reads_where_terrain, fusion_unrefined_reads_terrain_free, fusion_unrefined_reads_where_terrain, laser_unrefined_reads_terrain_free, laser_unrefined_reads_where_terrain, icp_terrain_free or icp_gated_terrain_free, found '$m'" >&2; exit 2 ;;
        esac > "$run.log" 2>&1 || { cat "$run.log"; exit 1; }
        pairs+=("$data/sim/$name/poses/$(basename "$seq").txt" "$run/poses.txt")
    done
    "$fusion" eval "${pairs[@]}" --json > "$out/eval_$m.json"
done
/usr/bin/python3 tools/validation_table.py "$out" "${models[@]}" | tee "$out/validation.md"
