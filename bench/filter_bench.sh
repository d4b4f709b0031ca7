#!/usr/bin/env bash
# Fast path against the reference path per kernel and parameter: the fast
# path's time and its error measured by --report (every texel up to 64^2
# faces, against the exhaustive quadrature), next to the reference path's time on the same
# input and output, measured in the same run.
#   bash bench/filter_bench.sh build/tools/ibl [scratch-dir] [size]
# Input: forest.exr reduced to 512 x 256 (so the reference takes seconds,
# not minutes); output: a vstrip cube of face `size` (default 32). Times are
# the library's filtering (report "seconds") for fast, and the wall time of
# the whole command for reference (its start-up, ~0.35 s, included).
set -euo pipefail
ibl=${1:-build/tools/ibl}
dir=${2:-$(mktemp -d)}
size=${3:-32}
src=/usr/share/blender/datafiles/studiolights/world/forest.exr
mkdir -p "$dir"
[ -s "$src" ] || { echo "no input $src (apt-get install blender-data)"; exit 1; }
"$ibl" convert "$src" "$dir/forest512.exr" --to latlong --size 512 --quiet
kernels=("phong --exponent 16" "phong --exponent 256" "gauss --sharpness 100" "ggx --roughness 0.3"
         "ggx --roughness 0.6" "ggx --roughness 1" "irradiance")
field() { grep -o "\"$1\": [^,}]*" | head -1 | sed 's/.*: //; s/"//g'; }
echo "| kernel | path | fast s | rms rel | max rel | reference s | reference / fast |"
echo "|---|---|---|---|---|---|---|"
for k in "${kernels[@]}"; do
    # shellcheck disable=SC2086
    json=$("$ibl" filter "$dir/forest512.exr" "$dir/fast.exr" --kernel $k --size "$size" --to vstrip --report --quiet)
    fast=$(field seconds <<< "$json")
    t0=$(date +%s.%N)
    # shellcheck disable=SC2086
    "$ibl" filter "$dir/forest512.exr" "$dir/ref.exr" --kernel $k --size "$size" --to vstrip --method reference --quiet
    t1=$(date +%s.%N)
    ref=$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.2f", b - a}')
    printf '| %s | %s | %.3f | %.2e | %.2e | %s | %.0fx |\n' "$k" "$(field path <<< "$json")" "$fast" \
        "$(field rms_rel_error <<< "$json")" "$(field max_rel_error <<< "$json")" "$ref" \
        "$(awk -v r="$ref" -v f="$fast" 'BEGIN{print r / (f > 0 ? f : 1e-3)}')"
done
