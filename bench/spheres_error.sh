#!/usr/bin/env bash
# The demo's row of seven spheres (scenes/spheres.json: mirror, spheremap,
# glossy phong 64, glossy ggx 0.3, chrome, diffuse SH 2, pbr copper 0.35)
# rendered by the GL front end and by the CPU reference (`ibl render
# --reference`, target relative standard error --target, default 1%), and
# compared sphere by sphere: relMSE and LDR-FLIP over each sphere's pixels.
# The background is made transparent (alpha masks the comparison), the
# image is W x (W * 64 / 350) at 1 sample per pixel, and each sphere is cut
# out as the 38-pixel-wide column (at W = 350) centred on it.
#
# Prints one row per sphere with its regression limit (twice the measured
# relMSE, two significant digits) and writes DIR/spheres_error.md. With
# --limits FILE (lines "material limit"), exits 1 when a sphere's relMSE is
# above its limit: tests/cli/render.sh runs it so, with the limits this
# script printed at the same size and target (tests/cli/spheres_limits.txt).
#   bash bench/spheres_error.sh build/tools/ibl DIR [--width W] [--target E] [--limits FILE]
set -euo pipefail
ibl=$1
dir=$2
shift 2
width=350 target=1% limits=
while [ $# -gt 0 ]; do
    case $1 in
        --width) width=$2; shift 2 ;;
        --target) target=$2; shift 2 ;;
        --limits) limits=$2; shift 2 ;;
        *) echo "spheres_error.sh: unknown option $1" >&2; exit 2 ;;
    esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$dir"
height=$((width * 64 / 350))
scene=$dir/spheres_transparent.json
sed -e '/"background"/,/}/c\  "background": "transparent",' "$root/scenes/spheres.json" > "$scene"
grep -q '"background": "transparent"' "$scene" || { echo "spheres_error.sh: could not rewrite the background" >&2; exit 1; }

field() { grep -o "\"$2\":[-+0-9.eE]*" <<< "$1" | head -1 | cut -d: -f2; }
t0=$(date +%s.%N)
gl=$("$ibl" render "$scene" "$dir/gl.exr" --width "$width" --height "$height" --samples 1 --json --quiet)
t1=$(date +%s.%N)
ref=$("$ibl" render "$scene" "$dir/ref.exr" --width "$width" --height "$height" --samples 1 \
    --reference --target-error "$target" --json --quiet)
t2=$(date +%s.%N)

# Sphere k (k = 0..6) sits at world x = 2.3 (k - 3); the camera (z = 24,
# fov_y 9 degrees) maps x to the pixel column W/2 + x W / (2 d tan(4.5 deg) aspect),
# d = 24.0075 the sphere centres' view depth; a column of 38/350 W pixels
# around it holds the sphere (radius ~17/350 W) and none of its neighbours.
materials=(mirror spheremap phong ggx chrome diffuse pbr)
cols=$(awk -v w="$width" -v h="$height" 'BEGIN {
    pi = atan2(0, -1); t = sin(4.5 * pi / 180) / cos(4.5 * pi / 180); a = w / h; cw = int(38 * w / 350 + 0.5)
    for (k = 0; k < 7; ++k) { x = 2.3 * (k - 3); c = w / 2 + x * w / (2 * 24.0075 * t * a); printf "%d ", int(c - cw / 2 + 0.5) }
    printf "%d\n", cw }')
read -r -a col <<< "$cols"
cw=${col[7]}
fail=0
report="| sphere | relMSE | FLIP | limit (2x) |\n|---|---|---|---|\n"
printf "%-10s %-10s %-8s %s\n" sphere relmse flip limit
for k in 0 1 2 3 4 5 6; do
    m=${materials[$k]}
    oiiotool "$dir/gl.exr" --cut "${cw}x${height}+${col[$k]}+0" -o "$dir/gl_$m.exr"
    oiiotool "$dir/ref.exr" --cut "${cw}x${height}+${col[$k]}+0" -o "$dir/ref_$m.exr"
    out=$("$ibl" compare "$dir/gl_$m.exr" "$dir/ref_$m.exr" --json)
    relmse=$(field "$out" relmse)
    flip=$(field "$out" flip)
    for v in "$relmse" "$flip"; do
        [[ $v =~ ^[0-9.]+([eE][-+]?[0-9]+)?$ ]] || { echo "spheres_error.sh: $m: no number in ibl compare's output ('$v')" >&2; exit 2; }
    done
    limit=$(awk -v r="$relmse" 'BEGIN { printf "%.2g", 2 * r }')
    printf "%-10s %-10s %-8.4f %s\n" "$m" "$(printf %.3e "$relmse")" "$flip" "$limit"
    report+="| $m | $(printf %.3e "$relmse") | $(printf %.4f "$flip") | $limit |\n"
    if [ -n "$limits" ]; then
        want=$(awk -v m="$m" '$1 == m { print $2 }' "$limits")
        [ -n "$want" ] || { echo "spheres_error.sh: $limits has no limit for $m" >&2; exit 2; }
        if awk -v r="$relmse" -v l="$want" 'BEGIN { exit !(r > l) }'; then
            echo "FAIL: $m relMSE $relmse above its limit $want" >&2
            fail=1
        fi
    fi
done
ref_s=$(field "$ref" seconds)
{
    echo "# GL against the reference on the demo spheres"
    echo
    echo "\`bash bench/spheres_error.sh IBL DIR --width $width --target $target\`: scenes/spheres.json, transparent"
    echo "background, ${width}x${height}, 1 sample per pixel; reference \`--reference --target-error $target\`"
    echo "($(field "$ref" integrals) integrals, mean relative standard error $(field "$ref" mean_rel_error), $ref_s s)."
    echo "GL frame $(field "$gl" frame_seconds) s, setup $(field "$gl" setup_seconds) s."
    echo
    printf "%b" "$report"
} > "$dir/spheres_error.md"
awk -v a="$t0" -v b="$t1" -v c="$t2" 'BEGIN { printf "GL %.1f s (end to end), reference %.1f s; table in ", b - a, c - b }'
echo "$dir/spheres_error.md"
exit $fail
