#!/usr/bin/env bash
# GL front end frame time against the raster baseline, in the same run:
# the Utah teapot at 100k triangles (subdivisions 40: 102,400 triangles),
# 512 x 512, 1 sample per pixel, forest.exr, on llvmpipe (OSMesa):
#   pbr   the glTF metallic-roughness material (GGX chain + DFG + SH)
#   flat  an unlit colour (the same triangles and fragments, no shading):
#         the raster baseline
# Prints the median frame time of --repeat 15 frames for each, their ratio,
# and the end-to-end wall time of the demo's spheres scene (the row of seven
# materials, scenes/spheres.json) as `make demo` renders it.
#   bash bench/render_bench.sh build/tools/ibl [scratch-dir]
set -euo pipefail
ibl=${1:-build/tools/ibl}
dir=${2:-$(mktemp -d)}
root=$(cd "$(dirname "$0")/.." && pwd)
probe=/usr/share/blender/datafiles/studiolights/world/forest.exr
mkdir -p "$dir"
[ -s "$probe" ] || { echo "no probe $probe (Debian package blender-data)"; exit 1; }

scene() {  # scene NAME MATERIAL_JSON
    cat > "$dir/$1.json" <<JSON
{"probe": {"path": "$probe"},
 "camera": {"position": [2.2, 1.2, 3.2], "target": [0, 0.45, 0], "fov_y": 28},
 "image": {"width": 512, "height": 512, "samples": 1},
 "background": "probe",
 "materials": {"m": $2},
 "objects": [{"shape": "teapot", "subdivisions": 40, "material": "m"}]}
JSON
}
scene pbr '{"type": "pbr", "base_color": [0.9, 0.6, 0.3], "metallic": 1, "roughness": 0.3}'
scene flat '{"type": "flat", "color": [0.5, 0.5, 0.5]}'

frame() { "$ibl" render "$dir/$1.json" "$dir/$1.exr" --repeat 15 --json --quiet; }
field() { sed -n "s/.*\"$2\":\([0-9.e+-]*\).*/\1/p" <<< "$1"; }
pbr=$(frame pbr)
flat=$(frame flat)
tp=$(field "$pbr" frame_seconds); tf=$(field "$flat" frame_seconds)
tpm=$(field "$pbr" frame_seconds_min); tfm=$(field "$flat" frame_seconds_min)
tri=$(field "$pbr" triangles)
renderer=$(sed -n 's/.*"renderer":"\([^"]*\)".*/\1/p' <<< "$pbr")
printf 'render: teapot %s triangles, 512x512, 1 spp, %s\n' "$tri" "$renderer"
printf '  pbr   frame %.4f s (median of 15; fastest %.4f s)\n' "$tp" "$tpm"
printf '  flat  frame %.4f s (raster baseline; fastest %.4f s)\n' "$tf" "$tfm"
awk -v a="$tp" -v b="$tf" 'BEGIN { printf "  pbr / flat = %.2f\n", a / b }'

t0=$(date +%s.%N)
"$ibl" render "$root/scenes/spheres.json" "$dir/spheres.png" --quiet
t1=$(date +%s.%N)
awk -v a="$t0" -v b="$t1" 'BEGIN { printf "render: scenes/spheres.json end to end %.2f s (wall)\n", b - a }'
