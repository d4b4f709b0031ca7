#!/usr/bin/env bash
# Outputs bit-identical between two ibl binaries (a refactoring's check):
# runs the same commands with OLD and NEW on a Blender probe and compares
# every output's pixels (every part) with oiiotool --diff at zero tolerance, and
# its ibl:* metadata with oiiotool --info (the command line excepted).
#   bash bench/identical.sh OLD_IBL NEW_IBL [scratch-dir]
set -euo pipefail
old=$(realpath "$1"); new=$(realpath "$2")
dir=${3:-$(mktemp -d)}
src=/usr/share/blender/datafiles/studiolights/world/forest.exr
sunrise=/usr/share/blender/datafiles/studiolights/world/sunrise.exr
root=$(cd "$(dirname "$0")/.." && pwd)
command -v idiff >/dev/null || { echo "idiff not installed (package openimageio-tools)"; exit 1; }
rm -rf "$dir"; mkdir -p "$dir/old" "$dir/new"

jobs() {  # jobs IBL OUT: every command, outputs into OUT
    local ibl=$1 o=$2
    # (--size 128: every layout by the gather path; the latlong at 256, as a
    # 128 latlong is an 8x downsample of the 1024 probe, which splats:
    # convert_splat.h, its own tests in test_convert.cpp)
    for to in vstrip hstrip hcross vcross sphere angular octahedral paraboloid; do
        "$ibl" convert "$src" "$o/conv_$to.exr" --to "$to" --size 128 --quiet
    done
    "$ibl" convert "$src" "$o/conv_latlong.exr" --to latlong --size 256 --quiet
    "$ibl" convert "$src" "$o/face_%s.exr" --to faces --size 64 --quiet
    "$ibl" convert "$src" "$o/conv_half.exr" --to vstrip --size 64 --format exr-half --quiet
    "$ibl" convert "$src" "$o/conv.hdr" --to latlong --size 256 --quiet
    "$ibl" convert "$src" "$o/conv.png" --to latlong --size 256 --exposure -2 --quiet
    "$ibl" convert "$o/conv.png" "$o/conv_from_png.exr" --to vstrip --size 32 --quiet
    "$ibl" convert "$o/face_%s.exr" "$o/conv_from_faces.exr" --from faces --to latlong --size 128 --quiet
    "$ibl" filter "$src" "$o/ggx_chain.exr" --kernel ggx --mips 5 --size 256 --to vstrip --quiet
    "$ibl" filter "$sunrise" "$o/irr.exr" --kernel irradiance --size 32 --to vstrip --quiet
    "$ibl" filter "$o/ggx_chain.exr" "$o/part2.exr" --part 2 --kernel phong --exponent 16 --size 16 --to vstrip --quiet
    "$ibl" synth sunsky "$o/synth.exr" --size 256 --quiet
    "$ibl" compare "$src" "$sunrise" --heatmap "$o/heat.png" > /dev/null
    if "$ibl" render --help >/dev/null 2>&1; then
        "$ibl" render "$root/scenes/spheres.json" "$o/spheres.exr" --width 350 --height 64 --quiet
        "$ibl" render "$root/scenes/spheres.json" "$o/spheres.png" --width 350 --height 64 --tonemap aces --quiet
    fi
}
jobs "$old" "$dir/old"
jobs "$new" "$dir/new"

fail=0; n=0; nparts=0
for a in "$dir"/old/*; do
    f=$(basename "$a"); b="$dir/new/$f"
    n=$((n + 1))
    if [ ! -s "$b" ]; then echo "MISSING $f"; fail=1; continue; fi
    # every part (idiff compares the first subimage only)
    parts=$(oiiotool --info "$a" 2>/dev/null | grep -oE '\([0-9]+ subimages\)' | grep -oE '[0-9]+' || true)
    parts=${parts:-1}
    nparts=$((nparts + parts))
    for ((p = 0; p < parts; p++)); do
        if ! oiiotool --fail 0 --warn 0 "$a" --subimage $p "$b" --subimage $p --diff >/dev/null 2>&1; then
            echo "DIFFERENT $f (part $p of $parts)"; oiiotool "$a" --subimage $p "$b" --subimage $p --diff 2>&1 | tail -3; fail=1
        fi
    done
    meta() { oiiotool --info -v "$1" 2>/dev/null | grep -E '^ +ibl:' | grep -v -e commandLine -e 'ibl:timings' | sed 's#/old/#/X/#g; s#/new/#/X/#g' | sort; }
    if [ "$(meta "$a")" != "$(meta "$b")" ]; then
        echo "METADATA $f"; diff <(meta "$a") <(meta "$b") | head -6; fail=1
    fi
done
[ $fail -eq 0 ] && echo "identical: $n outputs ($nparts images) of $(basename "$old") and $(basename "$new"), pixels and ibl:* metadata"
exit $fail
