#!/usr/bin/env bash
# `fusion golden` honours FUSION_ISA like every other command: FUSION_ISA=sse2 checks the SSE2 path
# only, and an unknown value is an error naming the variable (never a silent pass).
# Usage: tests/golden_isa_env.sh FUSION_BINARY WEIGHTS.fwt GOLDEN.bin
set -euo pipefail
fusion=$1 weights=$2 golden=$3
out=$(FUSION_ISA=sse2 "$fusion" golden "$weights" "$golden")
echo "$out"
grep -q "^sse2 " <<< "$out" || { echo "FAIL: FUSION_ISA=sse2: expected the sse2 path checked, found none"; exit 1; }
if grep -qE "^(avx2|avx512) " <<< "$out"; then echo "FAIL: FUSION_ISA=sse2: expected only sse2, found a higher path"; exit 1; fi
if err=$(FUSION_ISA=bogus "$fusion" golden "$weights" "$golden" 2>&1); then
  echo "FAIL: FUSION_ISA=bogus: expected an error, found success: $err"; exit 1
fi
grep -q "FUSION_ISA" <<< "$err" || { echo "FAIL: FUSION_ISA=bogus: expected a message naming FUSION_ISA, found: $err"; exit 1; }
echo "golden_isa_env: ok ($err)"
