#!/usr/bin/env bash
# Regenerate the tiny fusion-v1 golden fixtures of the C++ parity tests, deterministically.
#
# For each model kind (fusion, laser, camera): a random tiny checkpoint (fixed seed, non-trivial
# BatchNorm statistics), exported as tiny_<kind>.fwt (f32) with tiny_<kind>_golden.bin (4 cases);
# tiny_laser.fwt also holds a translation prior (format 3, head_translation.log_prior) from a
# synthetic cache (tests/train_caches.py, seeded);
# plus the same fusion checkpoint exported as f16, tiny_fusion_f16.fwt, whose golden (same inputs)
# is computed from the f16-rounded weights. Every file is then validated by the independent reader,
# which also re-runs the network in numpy and compares with the golden logits.
# Needs /usr/bin/python3 with torch (Debian python3-torch) and numpy. Usage: tests/golden/make_fixtures.sh
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tools="$(cd "$here/../../tools" && pwd)"
py=/usr/bin/python3
cases=4
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1

declare -A ckpt_seed=([fusion]=11 [laser]=12 [camera]=13)
declare -A input_seed=([fusion]=101 [laser]=102 [camera]=103)

"$py" "$here/../train_caches.py" "$work" 00:60:7 > /dev/null   # $work/c00: 59 pairs
declare -A prior=([fusion]="" [laser]="--translation-prior $work/c00" [camera]="")

for kind in fusion laser camera; do
  "$py" "$tools/make_random_checkpoint.py" --kind "$kind" --config tiny \
      --seed "${ckpt_seed[$kind]}" "$work/tiny_$kind.pt"
  # shellcheck disable=SC2086  # ${prior[...]}: zero or two words
  "$py" "$tools/export_weights.py" "$work/tiny_$kind.pt" "$here/tiny_$kind.fwt" --dtype f32 ${prior[$kind]} \
      --golden "$here/tiny_${kind}_golden.bin" --golden-cases "$cases" --seed "${input_seed[$kind]}"
done
"$py" "$tools/export_weights.py" "$work/tiny_fusion.pt" "$here/tiny_fusion_f16.fwt" --dtype f16 \
    --golden "$here/tiny_fusion_f16_golden.bin" --golden-cases "$cases" --seed "${input_seed[fusion]}"

for name in tiny_fusion tiny_laser tiny_camera tiny_fusion_f16; do
  "$py" "$tools/check_weight_file.py" --quiet "$here/$name.fwt" --golden "$here/${name}_golden.bin"
done
