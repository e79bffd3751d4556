#!/usr/bin/env bash
# docs/training.md's learning curves (docs/images/learning_curves_laser.png): CNN-Laser's validation σ_t and
# σ_r against training pairs seen, against training time, and against data volume.
#   volume: the recipe (tools/train.py defaults) on random subsets of FUSION_CURVE_SUBSETS distinct
#           training pairs of the first laser run's caches (worlds 0 and 1 and the drives, as in
#           tools/train_shipped.sh), each for the same compute (FUSION_CURVE_EPOCHS epochs
#           of 8000 pairs), beside the same run on all of them;
#   time:   the shipped laser run of tools/train_shipped.sh (RUNS_DIR/laser), when it exists, and the
#           chain of its warm starts (laser_warm, laser_balanced, laser_turns, laser_worlds)
#           as one line.
# Validation is the val-* caches (model selection worlds); nothing here reads a test sequence.
# Usage: experiments/learning_curves.sh DATA_ROOT RUNS_DIR OUT.png
#   FUSION_CURVE_SUBSETS ("8000 32000"), FUSION_CURVE_EPOCHS (6), FUSION_CURVE_JOBS (runs at a time,
#   default 2; one torch thread each).
set -euo pipefail
if [[ $# -ne 3 ]]; then
    echo "usage: $0 DATA_ROOT RUNS_DIR OUT.png   (DATA_ROOT as given to tools/make_kitti_split.sh)" >&2
    exit 2
fi
data=$(realpath -m -- "$1")    # paths are the caller's, resolved before the cd below
runs=$(realpath -m -- "$2")
png=$(realpath -m -- "$3")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
epochs=${FUSION_CURVE_EPOCHS:-6}
subsets=${FUSION_CURVE_SUBSETS:-8000 32000}
jobs=${FUSION_CURVE_JOBS:-2}
mkdir -p "$runs/curves"

run() {  # NAME MAX_PAIRS (0 = all)
    local out="$runs/curves/$1" resume=()
    [[ -f "$out/last.pt" ]] && resume=(--resume)
    /usr/bin/python3 tools/train.py --kind laser --config quarter-camera --epochs "$epochs" --threads 1 \
        --out "$out" "${resume[@]}" --train "$data"/cache/laser-[0-9][0-9]-w[01] "$data"/cache/laser-drive-* --val "$data"/cache/val-* --seed 0 \
        --augment --epoch-pairs 8000 --max-pairs "$2" >> "$runs/curves/$1.log" 2>&1 ||
        { echo "$0: the run $1 failed; the end of $runs/curves/$1.log:" >&2; tail -n 3 "$runs/curves/$1.log" >&2; return 1; }
}

pids=()
for n in $subsets 0; do
    name=$([[ $n == 0 ]] && echo all || echo "pairs-$n")
    run "$name" "$n" &
    pids+=($!)
    if (( ${#pids[@]} >= jobs )); then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
done
wait "${pids[@]}"

curves=()
for n in $subsets; do curves+=("$n pairs=$runs/curves/pairs-$n"); done
curves+=("all pairs=$runs/curves/all")
[[ -f "$runs/laser/train_log.jsonl" ]] && curves+=("shipped laser run=$runs/laser")
chain="$runs/laser"
for stage in laser_warm laser_balanced laser_turns laser_worlds; do
    [[ -f "$runs/$stage/train_log.jsonl" ]] && chain+=",$runs/$stage"
done
[[ $chain == *,* ]] && curves+=("then its warm starts=$chain")
PYTHONPATH=tools /usr/bin/python3 experiments/plot_learning_curves.py --out "$png" --volume \
    --title "CNN-Laser, validation worlds (04, 06, a drive)" "${curves[@]}"
