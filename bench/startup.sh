#!/usr/bin/env bash
# Start-up: wall time of small calls, best of N runs, each tool measured in
# the same run as its baselines (exrheader for the same EXR; cmgen's
# --help when Filament's tools are installed), with the page faults of the
# fastest run (the loader relocating shared libraries shows there).
#   bash bench/startup.sh build/tools/ibl [input.exr] [N]
set -euo pipefail
ibl=${1:-build/tools/ibl}
src=${2:-/usr/share/blender/datafiles/studiolights/world/forest.exr}
n=${3:-15}
[ -x "$ibl" ] || { echo "no ibl binary at $ibl"; exit 1; }
[ -s "$src" ] || { echo "no input $src"; exit 1; }

# best LABEL CMD...: the fastest of n wall times (bash's time, ms) and the
# minor page faults of one run (/usr/bin/time, measured apart: its own fork
# would count in the wall time).
best() {
    local label=$1; shift
    local bestms="" TIMEFORMAT=%R
    for _ in $(seq "$n"); do
        local s
        s=$( { time "$@" >/dev/null 2>&1; } 2>&1 ) || true
        local ms
        ms=$(awk -v s="$s" 'BEGIN { printf "%d", s * 1000000 }')
        if [ -z "$bestms" ] || [ "$ms" -lt "$bestms" ]; then bestms=$ms; fi
    done
    local flt
    /usr/bin/time -f "%R" -o /tmp/ibl_startup.$$ "$@" >/dev/null 2>&1 || true
    flt=$(tail -1 /tmp/ibl_startup.$$); rm -f /tmp/ibl_startup.$$
    printf '  %-34s %8.1f ms  %6d page faults\n' "$label" "$(awk "BEGIN{print $bestms/1000}")" "$flt"
    eval "ms_${label//[^a-z]/_}=$bestms"
}

echo "start-up, best of $n wall times ($(basename "$src"), $(nproc) cores):"
best "ibl --help" "$ibl" --help
best "ibl info" "$ibl" info "$src"
if command -v exrheader >/dev/null; then best "exrheader" exrheader "$src"; fi
if command -v cmgen >/dev/null; then best "cmgen --help" cmgen --help; fi
awk -v a="$ms_ibl___help" 'BEGIN { printf "  ibl --help: %.1f ms (goal: under 50 ms)\n", a / 1000 }'
awk -v a="$ms_ibl_info" 'BEGIN { printf "  ibl info:   %.1f ms (goal: under 50 ms)\n", a / 1000 }'
if [ -n "${ms_exrheader:-}" ]; then
    awk -v a="$ms_ibl_info" -v b="$ms_exrheader" \
        'BEGIN { printf "  ibl info reads the whole image and its statistics: %.1fx exrheader'"'"'s header-only time\n", a / (b > 0 ? b : 1) }'
fi
