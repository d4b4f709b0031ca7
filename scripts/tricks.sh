#!/usr/bin/env bash
# The lecture's rasterization tricks on one scene (scenes/tricks.json: a
# teapot and a steel sphere on a ground plane, the forest probe, a
# directional light along the probe's brightest direction), one render per
# step, each a variant of the scene file made with sed:
#   1 environment map only (no light)      2 + a light with a shadow map
#   3 planar shadows                       4 shadow volumes (+ wireframe)
#   5 + a transparent sphere, sorted       6 the same, order-independent (OIT)
#   7 the ground from its light map, read nearest (ibl lightmap: the probe and
#     the light baked with ray-cast occlusion)   8 the same, bilinear
#   9 the light map
# Usage: tricks.sh IBL SCENE OUT_DIR [FONT]; writes OUT_DIR/tricks_N_*.png
# and OUT_DIR/tricks_sheet.png, prints each render's frame time.
set -euo pipefail
IBL=$1 SCENE=$2 OUT=$3 FONT=${4:-}
mkdir -p "$OUT"
die() { echo "tricks: $*" >&2; exit 1; }

# A render of a scene file: its frame time and its labelled tile.
variant_file() {  # name, scene file, caption, extra flags
    local json frame name=$1 file=$2 caption=$3
    shift 3
    json=$("$IBL" render "$file" "$OUT/tricks_$name.png" --tonemap aces --quiet --json --repeat 3 "$@") ||
        die "ibl render $file failed"
    frame=$(printf '%s' "$json" | sed -n 's/.*"frame_seconds":\([0-9.e-]*\).*/\1/p')
    printf "  %-26s frame %6.1f ms  %s\n" "$name" "$(awk -v s="$frame" 'BEGIN { print s * 1000 }')" \
        "$OUT/tricks_$name.png"
    local text=()
    [ -n "$FONT" ] && text=(--text:x=10:y=26:size=20:color=1,1,1:font="$FONT" "$caption")
    oiiotool "$OUT/tricks_$name.png" "${text[@]}" -o "$OUT/tile_$name.png"
}
# A variant of the scene made with a sed program.
variant() {  # name, sed program, caption, extra flags
    local name=$1 prog=$2 caption=$3
    shift 3
    sed -e "$prog" "$SCENE" > "$OUT/tricks_$name.json"
    variant_file "$name" "$OUT/tricks_$name.json" "$caption" "$@"
}

no_veil='/"material": "veil"}/d'
variant 1_environment "$no_veil; s/\"lights\": \[.*\]/\"lights\": []/" "1 environment map only"
variant 2_shadow_map "$no_veil" "2 + sun light, shadow map (PCF 3x3)"
variant 3_planar "$no_veil; s/\"shadow\": \"map\"/\"shadow\": \"planar\"/" "3 planar (projected) shadows"
variant 4_volumes "$no_veil; s/\"shadow\": \"map\"/\"shadow\": \"volume\"/" "4 shadow volumes (z-fail), wireframe" \
    --show-volumes
variant 5_transparent "" "5 + transparent sphere (sorted)"
variant 6_oit "s/\"version\": 1,/\"version\": 1, \"transparency\": \"oit\",/" "6 the same, weighted blended OIT"
# 7, 8, 9: the ground's light map, baked (64^2, 256 samples a texel) and drawn
# unfiltered (nearest), filtered (bilinear), and the map itself
"$IBL" lightmap "$OUT/tricks_5_transparent.json" "$OUT/lightmap" --size 64 --samples 256 --quiet ||
    die "ibl lightmap failed"
variant_file 7_lightmap "$OUT/lightmap/tricks_5_transparent.json" "7 the ground's light map, unfiltered" \
    --lightmap-filter nearest
variant_file 8_lightmap_filtered "$OUT/lightmap/tricks_5_transparent.json" "8 the light map filtered (bilinear)"
size=$(oiiotool --info "$OUT/tricks_1_environment.png" | sed -n 's/.*: *\([0-9]*\) x *\([0-9]*\),.*/\1x\2/p')
text=()
[ -n "$FONT" ] && text=(--text:x=10:y=26:size=20:color=1,1,1:font="$FONT" "9 the light map (64^2, 1 chart)")
oiiotool "$OUT/lightmap/lightmap_0.exr" --mulc 0.25 --colorconvert linear sRGB --fit:pad=1 "$size" --ch R,G,B \
    "${text[@]}" -o "$OUT/tile_9_lightmap_texture.png"
oiiotool "$OUT"/tile_1_*.png "$OUT"/tile_2_*.png "$OUT"/tile_3_*.png "$OUT"/tile_4_*.png "$OUT"/tile_5_*.png \
    "$OUT"/tile_6_*.png "$OUT"/tile_7_*.png "$OUT"/tile_8_*.png "$OUT"/tile_9_*.png --mosaic:pad=4 3x3 \
    -o "$OUT/tricks_sheet.png"
rm -f "$OUT"/tile_*.png
echo "  sheet: $OUT/tricks_sheet.png"
