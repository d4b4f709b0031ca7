#!/usr/bin/env bash
# Seed corpora of the fuzz targets (fuzz/README in the top README's "Tests"):
#   make_corpus.sh OUT   writes OUT/probe, OUT/queries and OUT/scene
# Probes: small EXR (float, half, tiled, with the envmap / ibl:layout
# attributes, 4 channels), Radiance HDR and 8/16-bit PNG files made with
# oiiotool, in the aspect ratios layout detection knows (and square ones).
# Queries: CSV files like those of tests/cli/integrate.sh. Scenes:
# scenes/*.json and scenes in the style of tests/cli/render.sh.
# Everything is made here; nothing binary is kept in the repository.
set -euo pipefail
out=${1:?usage: make_corpus.sh OUT}
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out/probe" "$out/queries" "$out/scene"

# --- probes (kept small: libFuzzer's -max_len is taken from the seeds) ---
p=$out/probe
command -v oiiotool >/dev/null || { echo "make_corpus.sh: oiiotool not found (apt-get install openimageio-tools)" >&2; exit 1; }
n=0
probe() {  # probe GEOM CHANNELS EXT [oiiotool output options...]
    local geom=$1 nch=$2 ext=$3
    shift 3
    n=$((n + 1))
    oiiotool --pattern fill:topleft=0.1,0.2,0.3:topright=2,1,0.5:bottomleft=0,0,0:bottomright=4,4,4 \
        "$geom" 3 ${nch:+--ch "$nch"} "$@" -o "$p/seed$n.$ext" 2>/dev/null
}
for g in 8x4 2x12 12x2 8x6 6x8 4x4 5x3; do
    probe "$g" "" exr -d float
    probe "$g" "" exr -d half --compression zip
    probe "$g" "" hdr
    probe "$g" "" png -d uint8
done
probe 16x8 "" exr -d half --compression piz --tile 8 8
probe 16x8 "" exr -d float --compression rle
probe 16x8 "" exr -d half --compression pxr24
probe 16x8 "" exr -d half --compression b44
probe 16x8 "" exr -d half --compression dwaa
probe 16x8 "" exr --attrib envmap latlong
# a tiled MIP-mapped EXR (readExr reads its levels as parts)
oiiotool --pattern fill:topleft=0.1,0.2,0.3:topright=2,1,0.5 16x8 3 -d half --attrib envmap latlong \
    -otex "$p/seed_mip.exr" 2>/dev/null
probe 4x24 "" exr --attrib envmap cube
probe 12x2 "" exr --attrib ibl:layout hstrip
probe 4x4 "" exr --attrib ibl:layout faces
probe 4x4 "" exr --attrib ibl:layout octahedral
probe 8x6 "" exr --attrib ibl:layout vcross
probe 8x4 "R,G,B,A=1.0" exr -d half
probe 8x4 "R,G,B,A=0.5" png -d uint8
probe 8x4 "R,G,B" png -d uint16
probe 8x4 "R" png -d uint8
probe 8x4 "Y=R" exr -d half
probe 8x4 "R,G" exr -d half
n=$((n + 1)); oiiotool --pattern checker:width=2:height=2 8x4 3 -d float -o "$p/seed$n.tif" 2>/dev/null
n=$((n + 1)); oiiotool --pattern noise 8x4 3 -d uint8 -o "$p/seed$n.jpg" 2>/dev/null

# --- query files (tests/cli/integrate.sh style) ---
q=$out/queries
printf 'nx,ny,nz,vx,vy,vz\n0,1,0,0,1,0\n' > "$q/one.csv"
printf 'nx, ny, nz, vx, vy, vz\r\n0,1,0,0.6,0.8,0\r\n\r\n1,0,0,1,0,0\r\n' > "$q/crlf.csv"
printf '\n\t\nnx,ny,nz,vx,vy,vz\n 0 ,0, 1 ,\t0,0.5,1\n1e300,1e300,0,1,1,0\n-0,-1,0,0,-1,0\n' > "$q/spaces.csv"
printf 'nx,ny,nz,vx,vy,vz\n0,0,0,0,1,0\n0,1,0,0,-1,0\n1e-320,0,0,1,0,0\n' > "$q/bad_dirs.csv"
printf 'nx,ny,nz,vx,vy,vz\n0,1,0,0,1\n0,1,0,0,1,0,7\nnan,1,0,0,1,0\ninf,1,0,0,1,0\n0x1p3,1,0,0,1,0\n' > "$q/bad_rows.csv"
printf 'nx,ny,nz\n0,1,0\n' > "$q/bad_header.csv"
printf 'nx,ny,nz,vx,vy,vz\n' > "$q/header_only.csv"
{
    echo 'nx,ny,nz,vx,vy,vz'
    for k in $(seq 1 64); do echo "0.$k,1,-0.$k,0.$((k % 7)),1,0.$((k % 3))"; done
} > "$q/many.csv"

# --- scenes ---
s=$out/scene
cp "$root"/scenes/*.json "$s/"
# in the style of tests/cli/render.sh: its three-material scene, then every
# material, shape, background and probe field once
head='"probe": {"path": "probe.exr", "from": "latlong"}, "camera": {"position": [0, 0, 4], "target": [0, 0, 0], "fov_y": 30}'
head2='"image": {"width": 48, "height": 32, "samples": 2}'
mats='"materials": {"chrome": {"type": "mirror"}, "white": {"type": "diffuse", "albedo": [1, 1, 1]}, "metal": {"type": "pbr", "metallic": 1, "roughness": 0.4}}'
echo "{$head, $head2, \"background\": \"probe\", $mats, \"objects\": [
 {\"shape\": \"sphere\", \"radius\": 1, \"position\": [-1.2, 0, 0], \"material\": \"chrome\"},
 {\"shape\": \"cube\", \"size\": 1, \"position\": [1.2, 0, 0], \"rotate\": [30, 20, 0], \"material\": \"metal\"},
 {\"shape\": \"plane\", \"size\": 6, \"position\": [0, -1, 0], \"material\": \"white\"}]}" > "$s/good.json"
echo "{$head, $head2, \"version\": 1, \"background\": [0, 0, 0], \"materials\": {\"f\": {\"type\": \"flat\", \"color\": [1, 0, 0]},
 \"unused\": {\"type\": \"chrome\"}}, \"objects\": [{\"shape\": \"sphere\", \"material\": \"f\"}]}" > "$s/flat.json"
echo "{$head, $head2, \"background\": {\"blurred\": 0.5}, \"materials\": {
 \"g\": {\"type\": \"glossy\", \"kernel\": \"phong\", \"exponent\": 16, \"tint\": [1, 0.5, 0.2]},
 \"s\": {\"type\": \"spheremap\"}, \"c\": {\"type\": \"chrome\"}, \"d\": {\"type\": \"diffuse\", \"irradiance\": \"map\"},
 \"e\": {\"type\": \"diffuse\", \"sh_order\": 4}, \"k\": {\"type\": \"glossy\", \"kernel\": \"gauss\", \"sharpness\": 50}},
 \"objects\": [{\"shape\": \"torus\", \"major\": 1, \"minor\": 0.3, \"material\": \"g\"},
 {\"shape\": \"teapot\", \"subdivisions\": 2, \"scale\": 0.5, \"material\": \"s\"},
 {\"shape\": \"sphere\", \"scale\": [1, 2, 1], \"material\": \"c\"}, {\"shape\": \"plane\", \"material\": \"d\"},
 {\"shape\": \"cube\", \"material\": \"e\"}, {\"shape\": \"sphere\", \"material\": \"k\"}]}" > "$s/glossy.json"
echo "{$head, $mats, \"objects\": [{\"shape\": \"mesh\", \"path\": \"model.gltf\"},
 {\"shape\": \"mesh\", \"path\": \"m.obj\", \"material\": \"white\"}]}" > "$s/mesh.json"
echo "{\"probe\": {\"path\": \"probe.exr\", \"from\": \"hcross\", \"convention\": \"opengl\", \"rotate\": [0, 90, 0], \"exposure\": 1},
 \"background\": \"transparent\", $mats, \"objects\": [{\"shape\": \"sphere\", \"material\": \"chrome\"}]}" > "$s/cube_probe.json"
echo "{$head, $mats, \"objects\": [{\"shape\": \"sphere\", \"material\": \"mirorr\"}]}" > "$s/bad_material.json"
printf '{"probe": {"path": "p.exr"}, "objects": [{"shape": "sphere", "material": "m"}], "materials": {"m": {"type": "mirror"}}, "materials": {}}' > "$s/duplicate.json"
printf '{"probe": {"path": "p.exr", "exposure": 1e999}}' > "$s/overflow.json"
printf '{"probe": ' > "$s/truncated.json"
echo "make_corpus.sh: $(ls "$p" | wc -l) probes, $(ls "$q" | wc -l) query files, $(ls "$s" | wc -l) scenes in $out"
