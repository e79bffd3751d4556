#!/usr/bin/env bash
# The Python unit tests (tests/python) under pytest, with /usr/bin/python3 (Debian's torch).
# Usage: tests/python_unit.sh [TMPDIR]   Exit 77 (skip) when torch or pytest is missing.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py=/usr/bin/python3
for module in torch pytest; do
  if ! "$py" -c "import $module" 2>/dev/null; then
    echo "SKIP: /usr/bin/python3 cannot import $module (tools/install_deps.sh installs it)"
    exit 77
  fi
done
base=${1:-$(mktemp -d)}
mkdir -p "$base"
exec "$py" -m pytest -q -p no:cacheprovider --basetemp "$base/pytest" "$here/python"
