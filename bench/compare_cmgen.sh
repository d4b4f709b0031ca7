#!/usr/bin/env bash
# GGX prefiltered mip chain against Filament's cmgen (--ibl-ld) on the same
# machine, in the same run: forest.exr (Blender studio light, 1024 x 512),
# base size 256, best of 3 wall times per tool, the two tools interleaved.
#   ibl:   ibl filter IN out.exr --kernel ggx --mips 5 --size 256 --to vstrip
#          (256 -> 16, linear roughness k/4)
#   cmgen: cmgen --size=256 --ibl-ld=DIR IN (its own chain, 256 -> ...);
#          it cannot read DWAB EXRs, so both tools read one ZIP copy.
#   bash bench/compare_cmgen.sh build/tools/ibl [scratch-dir] [input.exr]
# Exits 0 with a message when cmgen (Debian libfilament-tools) is missing.
set -euo pipefail
ibl=${1:-build/tools/ibl}
dir=${2:-$(mktemp -d)}
src=${3:-/usr/share/blender/datafiles/studiolights/world/forest.exr}
mkdir -p "$dir"
command -v cmgen >/dev/null || { echo "cmgen not installed (apt-get install libfilament-tools): no comparison"; exit 0; }
command -v oiiotool >/dev/null || { echo "oiiotool not installed (package openimageio-tools)"; exit 1; }
[ -s "$src" ] || { echo "no input $src"; exit 1; }
in="$dir/input_zip.exr"
oiiotool "$src" --compression zip -o "$in"

run() {  # run LABEL CMD...: one wall time (s) into $dir/LABEL.times
    local label=$1; shift
    /usr/bin/time -f "%e %U %S" -o "$dir/time.txt" "$@" >/dev/null 2>"$dir/err.txt" || { cat "$dir/err.txt"; exit 1; }
    cat "$dir/time.txt" >> "$dir/$label.times"
}
rm -f "$dir/ibl.times" "$dir/cmgen.times"
rm -rf "$dir/cmgen_out"; mkdir -p "$dir/cmgen_out"
for _ in 1 2 3; do
    run ibl "$ibl" filter "$in" "$dir/ibl_chain.exr" --kernel ggx --mips 5 --size 256 --to vstrip --quiet
    run cmgen cmgen --quiet --size=256 --ibl-ld="$dir/cmgen_out" "$in"
done
best() { sort -n "$dir/$1.times" | head -1; }  # wall user sys of the fastest run
read -r ibl_t ibl_u ibl_s <<< "$(best ibl)"
read -r cm_t cm_u cm_s <<< "$(best cmgen)"
printf '%-6s %7.2f s wall  %7.2f s cpu  (best of 3)\n' ibl "$ibl_t" "$(awk "BEGIN{print $ibl_u+$ibl_s}")"
printf '%-6s %7.2f s wall  %7.2f s cpu  (best of 3)\n' cmgen "$cm_t" "$(awk "BEGIN{print $cm_u+$cm_s}")"
awk -v a="$ibl_t" -v b="$cm_t" 'BEGIN { printf "ibl filter --kernel ggx --mips 5 --size 256 is %.1fx faster than cmgen --ibl-ld --size=256 (wall)\n", b / (a > 0 ? a : 0.01) }'
