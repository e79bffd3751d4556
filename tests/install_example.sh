#!/usr/bin/env bash
# The installed package works for a user's project: `cmake --install` of this build into a temporary
# prefix, examples/ecu_loop configured and built against it with find_package(fusion_odometry), and
# run on a short generated sequence with a random-weight paper-size model.
# Usage: tests/install_example.sh BUILD_DIR FUSION_BINARY
set -euo pipefail
build=$1
fusion_bin=$2
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > /dev/null
cmake -S "$here/../examples/ecu_loop" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" > /dev/null
cmake --build "$work/build" -j2 > /dev/null
"$fusion_bin" sim --out "$work/seq" --sequence 0 --seed 5 --frames 30 --rings 8 --quiet
"$fusion_bin" random-weights "$work/model.fwt" > /dev/null
"$work/build/ecu_loop" "$work/model.fwt" "$work/seq/sequences/00" --no-wait
# The same loop through injected sensor faults, with single-sensor fallbacks: it must survive them.
"$fusion_bin" random-weights "$work/laser.fwt" --kind laser > /dev/null
"$fusion_bin" random-weights "$work/camera.fwt" --kind camera > /dev/null
"$work/build/ecu_loop" "$work/model.fwt" "$work/seq/sequences/00" --laser-fallback "$work/laser.fwt" --camera-fallback "$work/camera.fwt" --no-wait --inject-faults 3 | tee "$work/faults.log"
grep -q "survived" "$work/faults.log"
