#!/usr/bin/env bash
# The ibl demo: converts the forest probe into every layout (EXR and PNG),
# times each conversion, renders the GL front end's scenes (scenes/*.json:
# a mirror teapot, the row of materials, the metallic-roughness grid) and
# builds a labelled contact sheet of both.
#   bash scripts/demo.sh BUILD_IBL OUTDIR      (make demo: build/tools/ibl demo-out)
# IBL_DEMO_PROBE overrides the input probe (a 2:1 latlong).
set -euo pipefail

[ $# -eq 2 ] || { echo "usage: bash scripts/demo.sh /path/to/ibl OUTDIR" >&2; exit 2; }
IBL=$(realpath "$1")
OUT=$2
PROBE=${IBL_DEMO_PROBE:-/usr/share/blender/datafiles/studiolights/world/forest.exr}
FONT=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
LAYOUTS=(latlong vstrip hstrip hcross vcross faces sphere angular octahedral paraboloid)
TILE_W=320 TILE_H=250 IMG_W=300 IMG_H=210

die() { echo "demo: $*" >&2; exit 1; }
[ -x "$IBL" ] || die "$IBL is not an executable (run 'make build' first)"
[ -f "$PROBE" ] || die "$PROBE not found (Debian package blender-data; run 'make setup')"
command -v oiiotool >/dev/null || die "oiiotool not found (Debian package openimageio-tools; run 'make setup')"
labels=1
[ -f "$FONT" ] || { labels=0; echo "demo: $FONT not found (fonts-dejavu-core): contact sheet without labels" >&2; }

mkdir -p "$OUT/exr" "$OUT/png" "$OUT/tiles"
OUT=$(realpath "$OUT")
stem=$(basename "$PROBE" .exr)

# out_path DIR LAYOUT EXT -> the output name (a %s pattern for faces).
out_path() {
    if [ "$2" = faces ]; then echo "$OUT/$1/${stem}_faces_%s.$3"; else echo "$OUT/$1/${stem}_$2.$3"; fi
}

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%6.2f s", b - a }'; }

# convert_timed LAYOUT EXT: one conversion from the probe; prints its time.
convert_timed() {
    local out t0 t1
    out=$(out_path "$2" "$1" "$2")
    t0=$(now)
    "$IBL" convert "$PROBE" "$out" --to "$1" --quiet || die "ibl convert to $1 ($2) failed"
    t1=$(now)
    printf "  %-11s %-4s %s  %s\n" "$1" "$2" "$(elapsed "$t0" "$t1")" "$out"
}

# The PNG shown for a layout: faces are laid side by side first.
sheet_source() {
    if [ "$1" = faces ]; then
        local f=() face
        for face in px nx py ny pz nz; do f+=("$OUT/png/${stem}_faces_$face.png"); done
        oiiotool "${f[@]}" --mosaic:pad=2 6x1 -o "$OUT/tiles/faces_row.png"
        echo "$OUT/tiles/faces_row.png"
    else
        out_path png "$1" png
    fi
}

# image_size FILE -> WxH
image_size() { oiiotool --info "$1" | sed -n 's/.*: *\([0-9]*\) x *\([0-9]*\),.*/\1x\2/p'; }

# make_tile LAYOUT INDEX: the image fitted into a labelled grey tile.
make_tile() {
    local src label px text=()
    src=$(sheet_source "$1")
    label="$1  $(image_size "$src")"
    if [ "$1" = faces ]; then
        px=$(out_path png faces png)
        label="faces  6 x $(image_size "${px/\%s/px}")"
    fi
    [ $labels -eq 1 ] && text=(--text:x=$((TILE_W / 2)):y=$((TILE_H - 12)):size=18:color=1,1,1:xalign=center:font="$FONT" "$label")
    oiiotool "$src" --ch R,G,B --fit:pad=1 ${IMG_W}x${IMG_H} \
        --pattern constant:color=0.12,0.12,0.12 ${TILE_W}x${TILE_H} 3 --paste +10+6 "${text[@]}" \
        -o "$OUT/tiles/$(printf %02d "$2")_$1.png"
}

echo "demo: $PROBE ($(image_size "$PROBE"))"
echo "demo: converting into ${#LAYOUTS[@]} layouts"
total0=$(now)
for L in "${LAYOUTS[@]}"; do
    convert_timed "$L" exr
    convert_timed "$L" png
done
total1=$(now)
echo "demo: all conversions: $(elapsed "$total0" "$total1" | tr -d ' ')"

echo "demo: contact sheet"
rm -f "$OUT"/tiles/[0-9]*_*.png
i=0
for L in "${LAYOUTS[@]}"; do
    make_tile "$L" $i
    i=$((i + 1))
done
oiiotool "$OUT"/tiles/[0-9]*_*.png --mosaic:pad=4 5x2 -o "$OUT/tiles/layouts.png"

# The renders (ibl render, GL front end), when this build has it.
SCENES=(teapot spheres metal_rough)
ROOT=$(cd "$(dirname "$0")/.." && pwd)
if "$IBL" render --help >/dev/null 2>&1; then
    echo "demo: rendering scenes/*.json (GL front end)"
    mkdir -p "$OUT/render"
    for S in "${SCENES[@]}"; do
        scene="$ROOT/scenes/$S.json"
        if [ "$PROBE" != /usr/share/blender/datafiles/studiolights/world/forest.exr ]; then
            sed "s#/usr/share/blender/datafiles/studiolights/world/forest.exr#$(realpath "$PROBE")#" "$scene" \
                > "$OUT/render/$S.scene.json"
            scene="$OUT/render/$S.scene.json"
        fi
        t0=$(now)
        "$IBL" render "$scene" "$OUT/render/$S.exr" --quiet || die "ibl render $S failed"
        t1=$(now)
        "$IBL" render "$scene" "$OUT/render/$S.png" --tonemap aces --quiet || die "ibl render $S (png) failed"
        printf "  %-11s exr  %s  %s\n" "$S" "$(elapsed "$t0" "$t1")" "$OUT/render/$S.exr"
        caption=$S
        [ "$S" = spheres ] && caption="mirror | spheremap | glossy phong 64 | glossy ggx 0.3 | chrome | diffuse (SH) | pbr copper 0.35"
        [ "$S" = metal_rough ] && caption="pbr: metallic 1 (top), 0 (bottom); roughness 0 .. 1"
        text=()
        [ $labels -eq 1 ] && text=(--text:x=10:y=30:size=22:color=1,1,1:font="$FONT" "$caption")
        oiiotool "$OUT/render/$S.png" "${text[@]}" -o "$OUT/tiles/render_$S.png"
    done
    # Layouts on top; the row of materials under them; teapot and grid side by side at the bottom.
    LS=$(image_size "$OUT/tiles/layouts.png"); W=${LS%x*}; LH=${LS#*x}
    oiiotool "$OUT/tiles/render_spheres.png" --fit:pad=1 ${W}x300 -o "$OUT/tiles/r1.png"
    oiiotool "$OUT/tiles/render_teapot.png" --fit:pad=1 $(((W - 4) / 2))x500 "$OUT/tiles/render_metal_rough.png" \
        --fit:pad=1 $(((W - 4) / 2))x500 --mosaic:pad=4 2x1 -o "$OUT/tiles/r2.png"
    # (--paste: the image under the top of the stack goes onto the top one.)
    oiiotool "$OUT/tiles/layouts.png" --ch R,G,B --pattern constant:color=0.12,0.12,0.12 ${W}x$((LH + 808)) 3 \
        --paste +0+0 "$OUT/tiles/r1.png" --ch R,G,B --swap --paste +0+$((LH + 4)) \
        "$OUT/tiles/r2.png" --ch R,G,B --swap --paste +0+$((LH + 308)) -o "$OUT/contact_sheet.png"
    # The lecture's tricks: lights, shadows (map, planar, volumes), transparency.
    echo "demo: lights, shadows and transparency (scenes/tricks.json)"
    tricks_scene="$ROOT/scenes/tricks.json"
    if [ "$PROBE" != /usr/share/blender/datafiles/studiolights/world/forest.exr ]; then
        sed "s#/usr/share/blender/datafiles/studiolights/world/forest.exr#$(realpath "$PROBE")#" "$tricks_scene" \
            > "$OUT/render/tricks.scene.json"
        tricks_scene="$OUT/render/tricks.scene.json"
    fi
    tricks_font=""
    [ $labels -eq 1 ] && tricks_font=$FONT
    bash "$ROOT/scripts/tricks.sh" "$IBL" "$tricks_scene" "$OUT/tricks" "$tricks_font" || die "tricks failed"
else
    echo "demo: this ibl has no GL front end (IBL_BUILD_GL=OFF): no renders"
    cp "$OUT/tiles/layouts.png" "$OUT/contact_sheet.png"
fi

echo "demo: outputs"
echo "  EXR (float):   $OUT/exr/ ($(ls "$OUT/exr" | wc -l) files)"
echo "  PNG (sRGB):    $OUT/png/ ($(ls "$OUT/png" | wc -l) files)"
[ -d "$OUT/render" ] && echo "  renders:       $OUT/render/ (EXR linear, PNG sRGB with ACES tone curve)"
[ -f "$OUT/tricks/tricks_sheet.png" ] && echo "  tricks sheet:  $OUT/tricks/tricks_sheet.png (lights, shadows, transparency)"
echo "  contact sheet: $OUT/contact_sheet.png"
