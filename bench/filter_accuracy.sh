#!/usr/bin/env bash
# Accuracy of the fast filter path per kernel and real probe: the --report
# rms / max relative error against the exhaustive reference (every texel
# up to 64^2 faces) and the max channel error relative to the texel's
# luminance (issue 15's goal: <= 2%), the path taken, and for phong /
# gauss the mean radiance of the filtered map against the probe's (luminance integrals from `ibl info`;
# target within 0.5%). Prints a markdown table.
#   bash bench/filter_accuracy.sh build/tools/ibl [scratch-dir] [size]
# size: output cube face (default 64). A lobe narrower than an output texel
# is converted (path "convert": the texel's area average by definition),
# and the report then measures it against the exact area average of the
# source texels; ggx 0.05 filters from face ~460.
# The levels of a mip chain at face sizes 16-256: bench/filter_chain_accuracy.sh.
set -euo pipefail
ibl=${1:-build/tools/ibl}
dir=${2:-$(mktemp -d)}
size=${3:-64}
probes=/usr/share/blender/datafiles/studiolights/world
mkdir -p "$dir"
kernels=("phong --exponent 64" "gauss --sharpness 100" "ggx --roughness 0.05" "ggx --roughness 0.1"
         "ggx --roughness 0.3" "ggx --roughness 0.6" "ggx --roughness 1" "irradiance")
integral() { "$ibl" info "$1" | awk '/^luminance:/ {print $3}'; }
field() { grep -o "\"$1\": [^,}]*" | head -1 | sed 's/.*: //; s/"//g'; }
echo "| probe | kernel | path | rms rel | max rel | max channel / luminance | seconds | mean radiance / probe |"
echo "|---|---|---|---|---|---|---|---|"
for p in "$probes"/*.exr; do
    name=$(basename "$p" .exr)
    src_int=$(integral "$p")
    for k in "${kernels[@]}"; do
        # shellcheck disable=SC2086
        json=$("$ibl" filter "$p" "$dir/out.exr" --kernel $k --size "$size" --to vstrip --report --quiet)
        ratio="-"
        case $k in phong*|gauss*) ratio=$(awk -v a="$(integral "$dir/out.exr")" -v b="$src_int" 'BEGIN{printf "%.4f", a/b}') ;; esac
        printf '| %s | %s | %s | %.2e | %.2e | %.2e | %.2f | %s |\n' "$name" "$k" "$(field path <<< "$json")" \
            "$(field rms_rel_error <<< "$json")" "$(field max_rel_error <<< "$json")" \
            "$(field max_channel_rel_error <<< "$json")" "$(field seconds <<< "$json")" "$ratio"
    done
done
