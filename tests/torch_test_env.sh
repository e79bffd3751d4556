# Sourced by the shell tests that run the Python tools (train_smoke.sh, train_ddp.sh,
# python_export_parity.sh): the paths, the torch interpreter, the skip, the scratch folder.
#   skip_unless_python 'PYTHON STATEMENT' 'WHAT IS MISSING'   exit 77 (ctest: skipped) when it fails
#   make_work NAME [TMPDIR]                                    $work: a fresh folder, removed at exit
here="$(cd "$(dirname "${BASH_SOURCE[1]}")" && pwd)"
tools="$here/../tools"
py=/usr/bin/python3

skip_unless_python() {
  if ! "$py" -c "$1" 2>/dev/null; then
    echo "SKIP: /usr/bin/python3 cannot $2"
    exit 77
  fi
}

make_work() {
  if [ $# -ge 2 ] && [ -n "$2" ]; then
    mkdir -p "$2"
    work=$(mktemp -d "$2/$1.XXXXXX")
  else
    work=$(mktemp -d)
  fi
  trap 'rm -rf "$work"' EXIT
}
