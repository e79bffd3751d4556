#!/usr/bin/env bash
# The include chain kernels < model < odometer < data < sim (tools/check_layers.py) holds in the
# tree, and the check is not blind: a copy of the tree with one deliberate wrong-way include
# (a kernel header including the data layer's errors) must fail, naming the file and line.
# Usage: tests/include_layers.sh ROOT
set -euo pipefail
root=$1
python3 "$root/tools/check_layers.py" "$root"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/include" "$work/tools"
cp -r "$root/include/fusion" "$work/include/"
cp -r "$root/src" "$work/"
lines=$(wc -l < "$work/include/fusion/kernels/conv2d.hpp")
echo '#include "fusion/data/data_error.hpp"' >> "$work/include/fusion/kernels/conv2d.hpp"
if python3 "$root/tools/check_layers.py" "$work" 2> "$work/err"; then
  echo "FAIL: a kernels header including fusion/data/ passed the check"; exit 1
fi
grep -q "include/fusion/kernels/conv2d.hpp:$((lines + 1)): the kernels layer includes" "$work/err" \
  || { echo "FAIL: the error does not name the file and line:"; cat "$work/err"; exit 1; }
cat "$work/err"
echo "OK: the deliberate wrong-way include was caught"
