#!/usr/bin/env bash
# File-to-file comparison with OpenEXR's exrenvmap on the same machine, in
# the same run: a 4096x2048 float latlong EXR (sun and sky) to a 1024 cube,
# half-float output. Prints wall times, peak memory and the ratios.
#   bash bench/compare_exrenvmap.sh build/tools/ibl [scratch-dir]
set -euo pipefail
ibl=${1:-build/tools/ibl}
dir=${2:-$(mktemp -d)}
mkdir -p "$dir"
in="$dir/sunsky4096.exr"
[ -s "$in" ] || "$ibl" synth sunsky "$in" --to latlong --size 4096 --quiet
command -v exrenvmap >/dev/null || { echo "exrenvmap not installed (package openexr)"; exit 1; }

measure() {  # measure LABEL CMD...: best of 3 wall seconds and peak RSS (MB)
    local label=$1; shift
    local best="" rss=""
    for _ in 1 2 3; do
        /usr/bin/time -f "%e %M" -o "$dir/time.txt" "$@" >/dev/null 2>"$dir/err.txt" || { cat "$dir/err.txt"; exit 1; }
        read -r t m < "$dir/time.txt"
        if [ -z "$best" ] || awk "BEGIN{exit !($t < $best)}"; then best=$t; rss=$m; fi
    done
    printf '%-10s %7.2f s  peak %6.0f MB\n' "$label" "$best" "$(awk "BEGIN{print $rss/1024}")"
    eval "${label//-/_}_t=$best"
}

measure ibl "$ibl" convert "$in" "$dir/ibl_vstrip.exr" --to vstrip --size 1024 --format exr-half --quiet
measure exrenvmap exrenvmap -li -c -w 1024 "$in" "$dir/exrenvmap_cube.exr"
awk -v a="$ibl_t" -v b="$exrenvmap_t" 'BEGIN { printf "ibl convert is %.1fx faster than exrenvmap -li -c -w 1024\n", b / a }'
in_mb=$(( $(stat -c %s "$in") / 1048576 ))
echo "input file ${in_mb} MB on disk; in memory 4096x2048x3 float = 96 MB, output 1024x6144x3 float = 72 MB"
