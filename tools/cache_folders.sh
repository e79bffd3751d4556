# Sourced by tools/train_shipped.sh and tools/train_wide.sh: `caches PATTERN` prints the cache
# folders of tools/make_kitti_split.sh under "$data"/cache matching PATTERN, or stops the script
# naming the pattern when there are none.
caches() {
    local found=("$data"/cache/$1)
    [[ -f "${found[0]}/meta.json" ]] || { echo "$0: $data/cache/$1: expected caches of tools/make_kitti_split.sh, found none" >&2; exit 1; }
    echo "${found[@]}"
}
