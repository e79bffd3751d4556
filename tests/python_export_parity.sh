#!/usr/bin/env bash
# Exporter-to-engine parity on fresh exports: random PyTorch checkpoints (tools/make_random_checkpoint.py)
# of every kind, tiny and — with --paper — paper-size fusion-v1, exported with golden vectors
# by tools/export_weights.py (f32 and f16), then `fusion golden` on every kernel path this
# machine can run (tolerance 1e-4). Skips (exit 77) when /usr/bin/python3 has no torch.
# Usage: tests/python_export_parity.sh FUSION_BINARY [--paper]
set -euo pipefail
fusion_bin=$1
mode=${2:-tiny}
source "$(dirname "${BASH_SOURCE[0]}")/torch_test_env.sh"
skip_unless_python "import torch" "import torch (apt-get install python3-torch)"
make_work python_export_parity
export OMP_NUM_THREADS=2
if [ "$mode" = "--paper" ]; then
  "$py" "$tools/make_random_checkpoint.py" --kind fusion --config paper --seed 21 "$work/paper.pt"
  "$py" "$tools/export_weights.py" "$work/paper.pt" "$work/paper.fwt" --golden "$work/paper_golden.bin" --golden-cases 2 --seed 22
  "$fusion_bin" info "$work/paper.fwt" | head -n 2
  "$fusion_bin" golden "$work/paper.fwt" "$work/paper_golden.bin"
  exit 0
fi
seed=31
for kind in fusion laser; do   # the laser branch as tools/train.py trains it: BatchNorm and difference input folded
  "$py" "$tools/make_random_checkpoint.py" --kind "$kind" --config tiny --seed "$seed" --laser-recipe "$work/$kind-recipe.pt"
  "$py" "$tools/export_weights.py" "$work/$kind-recipe.pt" "$work/$kind-recipe.fwt" \
      --golden "$work/$kind-recipe.bin" --golden-cases 3 --seed $((seed + 1))
  echo "== $kind f32, laser recipe (BatchNorm1d + difference input folded)"
  "$fusion_bin" golden "$work/$kind-recipe.fwt" "$work/$kind-recipe.bin"
  seed=$((seed + 2))
done
for kind in fusion laser camera; do
  for dtype in f32 f16; do
    "$py" "$tools/make_random_checkpoint.py" --kind "$kind" --config tiny --seed "$seed" "$work/$kind.pt"
    "$py" "$tools/export_weights.py" "$work/$kind.pt" "$work/$kind-$dtype.fwt" --dtype "$dtype" \
        --golden "$work/$kind-$dtype.bin" --golden-cases 3 --seed $((seed + 1))
    echo "== $kind $dtype"
    "$fusion_bin" golden "$work/$kind-$dtype.fwt" "$work/$kind-$dtype.bin"
    seed=$((seed + 2))
  done
done
