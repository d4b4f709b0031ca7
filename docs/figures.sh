#!/usr/bin/env bash
# Regenerates the figures of docs/ from the demo probe (forest.exr):
#   docs/images/spheremap_limits.png  mirror (cube map, exact) | spheremap
#       (GL_SPHERE_MAP of the mirror-ball map made for this camera) | their
#       difference x 4, on the teapot: equal where the view is reflected
#       back, smeared where reflections point away from the camera (the
#       sphere map's singular rim: the handle's and spout's outer sides, the
#       lid's rim seen edge-on).
#   bash docs/figures.sh build/tools/ibl
set -euo pipefail
ibl=$(realpath "${1:-build/tools/ibl}")
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# A checker probe (32 cells around the equator) shows texel-scale warping.
"$ibl" synth checker "$tmp/checker.exr" --size 1024 --cells 32 --quiet 2>/dev/null ||
    "$ibl" synth checker "$tmp/checker.exr" --size 1024
probe=$tmp/checker.exr
font=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
for m in mirror spheremap; do
    cat > "$tmp/$m.json" <<JSON
{"probe": {"path": "$probe"},
 "camera": {"position": [2.6, 1.6, 2.4], "target": [0, 0.45, 0], "fov_y": 28},
 "image": {"width": 400, "height": 320, "samples": 2},
 "background": [0.15, 0.15, 0.15],
 "materials": {"m": {"type": "$m"}},
 "objects": [{"shape": "teapot", "subdivisions": 16, "rotate": [20, 0, 0], "material": "m"}]}
JSON
    "$ibl" render "$tmp/$m.json" "$tmp/$m.exr" --quiet
done
oiiotool "$tmp/mirror.exr" "$tmp/spheremap.exr" --absdiff -o "$tmp/diff.exr"
for m in mirror spheremap diff; do
    label=$m; [ $m = diff ] && label="|difference|"
    oiiotool "$tmp/$m.exr" --colorconvert linear sRGB --text:x=10:y=24:size=18:color=1,1,1:font="$font" "$label" \
        -d uint8 -o "$tmp/$m.png"
done
oiiotool "$tmp/mirror.png" "$tmp/spheremap.png" "$tmp/diff.png" --mosaic:pad=4 3x1 -o "$root/docs/images/spheremap_limits.png"
echo "wrote $root/docs/images/spheremap_limits.png"
