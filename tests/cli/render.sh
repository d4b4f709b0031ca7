# `ibl render`: a scene renders to EXR and PNG with its JSON report and AOVs,
# deterministically; every bad scene gives one line naming the file and the
# JSON path, exit 1, and writes nothing (existing outputs untouched).
source "$(dirname "$0")/lib.sh"

step "inputs"
expect_ok "$IBL" synth linear probe.exr --size 128 --value 1,1,1 --gradient 0.5,0.3,0.2 --direction 0,1,0
scene() {  # scene FILE MATERIALS_JSON OBJECTS_JSON [EXTRA_TOP_LEVEL]
    cat > "$1" <<JSON
{"probe": {"path": "probe.exr", "from": "latlong"},
 "camera": {"position": [0, 0, 4], "target": [0, 0, 0], "fov_y": 30},
 "image": {"width": 48, "height": 32, "samples": 2},
 "background": "probe",
 "materials": $2,
 "objects": $3 ${4:-}}
JSON
}
MATS='{"chrome": {"type": "mirror"}, "white": {"type": "diffuse", "albedo": [1, 1, 1]},
       "metal": {"type": "pbr", "metallic": 1, "roughness": 0.4}}'
OBJS='[{"shape": "sphere", "radius": 1, "position": [-1.2, 0, 0], "material": "chrome"},
       {"shape": "cube", "size": 1, "position": [1.2, 0, 0], "rotate": [30, 20, 0], "material": "metal"},
       {"shape": "plane", "size": 6, "position": [0, -1, 0], "material": "white"}]'
scene good.json "$MATS" "$OBJS"
ok "scene written"

step "renders EXR and PNG, with a one-line JSON report"
expect_ok "$IBL" render good.json out.exr --json --quiet
expect_file out.exr
grep -q '"triangles":' "$LOG/stdout" || die "no triangles in --json"
[ "$(wc -l < "$LOG/stdout")" -eq 1 ] || die "--json is not one line"
for k in width height setup_seconds upload_seconds frame_seconds maps renderer; do
    grep -q "\"$k\":" "$LOG/stdout" || die "--json has no $k"
done
[ "$(json_number "$LOG/stdout" width)" = 48 ] || die "width is not 48"
grep -q 'llvmpipe\|softpipe\|Mesa' "$LOG/stdout" || die "no GL renderer string"
ok "json has the sizes, timings, maps and renderer"
oiiotool --info -v out.exr > "$LOG/info.txt" || die "oiiotool cannot read out.exr"
grep -q '48 x  *32' "$LOG/info.txt" || die "out.exr is not 48 x 32: $(head -1 "$LOG/info.txt")"
grep -q 'ibl:products' "$LOG/info.txt" || die "out.exr has no ibl:products metadata"
grep -q 'ibl:scene' "$LOG/info.txt" || die "out.exr has no ibl:scene metadata"
ok "out.exr: 48 x 32 with metadata"
expect_ok "$IBL" render good.json out.png --tonemap aces --quiet
expect_file out.png
expect_ok "$IBL" render good.json small.exr --width 24 --height 16 --samples 1 --quiet
oiiotool --info small.exr | grep -q '24 x  *16' || die "--width/--height not applied"
ok "overrides applied"

step "only the maps the materials read"
expect_ok "$IBL" render good.json out2.exr --json --quiet
grep -q 'radiance cube' "$LOG/stdout" || die "mirror without a radiance cube"
grep -q 'ggx chain' "$LOG/stdout" || die "pbr without a GGX chain"
grep -q 'dfg table' "$LOG/stdout" || die "pbr without a DFG table"
grep -q '"readers":\["chrome","background"\]' "$LOG/stdout" || die "the radiance cube is not shared by the mirror and the background"
grep -q '"product":"ggx chain [0-9] levels 32^2"' "$LOG/stdout" || die "the chain is not sized from the 128 x 64 probe (32^2 faces)"
! grep -q 'sphere map\|chrome cube\|irradiance cube' "$LOG/stdout" || die "maps no material reads were made"
scene flat.json '{"f": {"type": "flat", "color": [1, 0, 0]}, "unused": {"type": "chrome"}}' \
      '[{"shape": "sphere", "material": "f"}]' ', "version": 1'
sed -i 's/"background": "probe"/"background": [0, 0, 0]/' flat.json
expect_ok "$IBL" render flat.json flat.exr --json --quiet
grep -q '"maps":\[\]' "$LOG/stdout" || die "a flat scene on a colour background made maps: $(cat "$LOG/stdout")"
ok "flat scene: no maps at all (the unused chrome material makes none)"

step "deterministic: the same scene twice gives the same pixels"
expect_ok "$IBL" render good.json again.exr --quiet
idiff -fail 0 -failpercent 0 out.exr again.exr > "$LOG/idiff.txt" 2>&1 || die "two renders differ: $(tail -3 "$LOG/idiff.txt")"
ok "identical pixels"

step "AOVs"
expect_ok "$IBL" render good.json aov.exr --aov normal,depth,mask --quiet
for a in normal depth mask; do expect_file "aov.$a.exr"; done
ok "aov.normal.exr, aov.depth.exr, aov.mask.exr"
# The mask is the covered fraction: in [0, 1], 1 at the sphere's centre pixel
# (column 12 of 48: x = -1.2 at distance 4), 0 in the top-left corner (sky).
read -r mmin mmax < <(oiiotool aov.mask.exr --printstats 2>/dev/null | sed -n 's/.*Min: *\([-0-9.e]*\).*/\1/p; s/.*Max: *\([-0-9.e]*\).*/\1/p' | head -2 | tr '\n' ' ')
near "$mmin" 0 0 1e-6 && near "$mmax" 1 0 1e-6 || die "mask range $mmin .. $mmax (expected 0 .. 1)"
ok "mask in [0, 1] with both ends reached"

step "bad scenes: one line naming file and JSON path, exit 1, nothing written"
make_constant existing.exr 8x8 0.5
sum=$(sha256sum existing.exr)
scene bad_material.json "$MATS" '[{"shape": "sphere", "material": "mirorr"}]'
expect_error 1 "bad_material.json: objects[0].material: unknown material 'mirorr'" "$IBL" render bad_material.json new.exr
expect_error 1 "bad_material.json: objects[0].material" "$IBL" render bad_material.json existing.exr
[ "$(sha256sum existing.exr)" = "$sum" ] || die "existing.exr was clobbered by a failed render"
ok "existing output untouched"
scene missing_probe.json "$MATS" "$OBJS"
sed -i 's/"probe.exr"/"nowhere.exr"/' missing_probe.json
expect_error 1 "missing_probe.json: probe.path: 'nowhere.exr' not found" "$IBL" render missing_probe.json new.exr
printf '{"asset": {"version": "2.0"}, "meshes": [' > broken.gltf
scene bad_mesh.json "$MATS" '[{"shape": "mesh", "path": "broken.gltf", "material": "chrome"}]'
expect_error 1 "bad_mesh.json: objects[0].path: " "$IBL" render bad_mesh.json new.exr
grep -q "broken.gltf" "$LOG/stderr" || die "the mesh error does not name broken.gltf"
scene zero.json "$MATS" "$OBJS"
sed -i 's/"width": 48/"width": 0/' zero.json
expect_error 1 "zero.json: image.width" "$IBL" render zero.json new.exr
scene camera.json "$MATS" "$OBJS"
sed -i 's/"target": \[0, 0, 0\]/"target": [0, 0, 4]/' camera.json
expect_error 1 "camera.json: camera.target: equals camera.position" "$IBL" render camera.json new.exr
scene huge.json "$MATS" "$OBJS"
sed -i 's/"fov_y": 30/"fov_y": 1e999/' huge.json
expect_error 1 "huge.json: camera.fov_y" "$IBL" render huge.json new.exr
scene nan.json "$MATS" "$OBJS"
sed -i 's/"fov_y": 30/"fov_y": NaN/' nan.json
expect_error 1 "nan.json: JSON syntax error" "$IBL" render nan.json new.exr
scene unknown_key.json "$MATS" "$OBJS"
sed -i 's/"fov_y": 30/"fov_y": 30, "fovy": 30/' unknown_key.json
expect_error 1 "unknown_key.json: camera.fovy" "$IBL" render unknown_key.json new.exr
expect_error 1 "nothere.json" "$IBL" render nothere.json new.exr

scene unreadable_probe.json "$MATS" "$OBJS"
echo "not an image" > text.exr
sed -i 's/"probe.exr"/"text.exr"/' unreadable_probe.json
expect_error 1 "unreadable_probe.json: probe.path: " "$IBL" render unreadable_probe.json new.exr
grep -q "text.exr" "$LOG/stderr" || die "the probe error does not name text.exr"

step "bad usage: exit 2"
expect_error 2 "--width must be in [1, 16384], not 0" "$IBL" render good.json new.exr --width 0
expect_error 2 "--samples" "$IBL" render good.json new.exr --samples 17
expect_error 2 "out.tif" "$IBL" render good.json out.tif
expect_error 2 "--tonemap" "$IBL" render good.json new.png --tonemap filmic
expect_error 2 "--exposure" "$IBL" render good.json new.exr --exposure 1
expect_error 2 "--aov" "$IBL" render good.json new.exr --aov albedo

step "--reference: the CPU ground truth beside the GL image"
# A mirror sphere: both renderers reflect the same probe (the GL through a
# cube map), so they agree to the cube's resampling.
scene mirror.json '{"chrome": {"type": "mirror"}}' '[{"shape": "sphere", "radius": 1, "material": "chrome"}]'
expect_ok "$IBL" render mirror.json gl.exr --quiet
expect_ok "$IBL" render mirror.json ref.exr --reference --json --quiet
expect_file ref.exr
expect_file ref.stderr.exr
for k in method seconds integrals max_rel_error rays; do
    grep -q "\"$k\":" "$LOG/stdout" || die "--reference --json has no $k"
done
[ "$(json_number "$LOG/stdout" rays)" = $((48 * 32 * 4)) ] || die "rays is not 48 x 32 x 2^2"
oiiotool --info -v ref.exr > "$LOG/info.txt" || die "oiiotool cannot read ref.exr"
grep -q 'ibl:reference' "$LOG/info.txt" || die "ref.exr has no ibl:reference metadata"
expect_similar ref.exr gl.exr 0.05 2 0.3
# Deterministic for a seed; the diffuse plane's MC error is in the stderr image.
expect_ok "$IBL" render good.json r1.exr --reference --mc-samples 16 --threads 1 --quiet
expect_ok "$IBL" render good.json r2.exr --reference --mc-samples 16 --threads 2 --quiet
oiiotool r1.exr r2.exr --fail 0 --diff > "$LOG/diff.txt" 2>&1 || die "--reference differs between 1 and 2 threads"
grep -q "PASS" "$LOG/diff.txt" || die "--reference differs between 1 and 2 threads: $(tail -1 "$LOG/diff.txt")"
ok "--reference gives the same pixels at 1 and 2 threads"
expect_ok "$IBL" render good.json r3.exr --reference --mc-samples 8 --target-error 2% --json --quiet
[ "$(json_number "$LOG/stdout" pixels_over_target)" = 0 ] || die "pixels over the 2% target remain"
awk -v x="$(json_number "$LOG/stdout" max_rel_error)" 'BEGIN { exit !(x > 0 && x <= 0.02) }' ||
    die "max_rel_error $(json_number "$LOG/stdout" max_rel_error) is not in (0, 2%]"
ok "--target-error 2% reached in $(json_number "$LOG/stdout" rounds) rounds"
expect_error 2 "--method" "$IBL" render good.json new.exr --reference --method sh
expect_error 2 "--target-error" "$IBL" render good.json new.exr --reference --target-error 150%
expect_error 2 "--target-error" "$IBL" render good.json new.exr --reference --method reference --target-error 1%
expect_error 2 "only with --reference" "$IBL" render good.json new.exr --mc-samples 64
expect_error 2 "--aov" "$IBL" render good.json new.exr --reference --aov normal

step "GL against the reference: regression thresholds (twice the measured relMSE)"
# sunsky (a 0.27-degree sun of 1e5 over a sky), one sphere on a transparent
# background (alpha masks the comparison). Measured on the project VM:
# irradiance map 1.2e-5, SH order 2 1.6e-3 (the sun rings in 9 coefficients),
# pbr metal p = 0.5 6.8e-3 (the split sum under a sun), the same with
# specular "fis" at 1024 samples 1.6e-3 (the split's error gone; what is
# left is the sampling of a 0.27-degree sun by 1024 filtered taps).
expect_ok "$IBL" synth sunsky sky.exr --size 256
for case in "d_map 3e-5" "d_sh 3e-3" "pbr 1.5e-2" "pbr_fis 3.3e-3"; do
    read -r mat limit <<<"$case"
    cat > "gvr_$mat.json" <<JSON
{"probe": {"path": "sky.exr", "from": "latlong"},
 "camera": {"position": [0, 0, 4], "target": [0, 0, 0], "fov_y": 30},
 "image": {"width": 32, "height": 32, "samples": 1},
 "background": "transparent",
 "materials": {"d_map": {"type": "diffuse", "irradiance": "map"}, "d_sh": {"type": "diffuse"},
               "pbr": {"type": "pbr", "metallic": 1, "roughness": 0.5},
               "pbr_fis": {"type": "pbr", "metallic": 1, "roughness": 0.5, "specular": "fis", "fis_samples": 1024}},
 "objects": [{"shape": "sphere", "radius": 1, "material": "$mat"}]}
JSON
    expect_ok "$IBL" render "gvr_$mat.json" "gvr_${mat}_gl.exr" --quiet
    expect_ok "$IBL" render "gvr_$mat.json" "gvr_${mat}_ref.exr" --reference --target-error 0.5% --quiet
    expect_ok "$IBL" compare "gvr_${mat}_gl.exr" "gvr_${mat}_ref.exr" --json --fail-above "relmse=$limit"
    grep -q '"mask":"alpha' "$LOG/stdout" || die "the comparison is not masked by alpha"
done

step "GL against the reference on the demo spheres (limits: twice what bench/spheres_error.sh measured)"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
TIMEOUT=200 expect_ok bash "$ROOT/bench/spheres_error.sh" "$IBL" spheres --width 350 --target 1% \
    --limits "$ROOT/tests/cli/spheres_limits.txt"

step "lights, shadows and transparency: the passes a frame draws, and what the reference refuses"
LIGHTS=', "lights": [{"type": "directional", "direction": [0.3, -1, 0.2], "intensity": 2, "shadow": "map", "pcf": 1},
                    {"type": "point", "position": [0, 3, 1], "intensity": 5, "shadow": "volume"}]'
scene lit.json "$MATS" "$OBJS" "$LIGHTS"
expect_ok "$IBL" render lit.json lit.exr --json --quiet
grep -q '"passes":\["shadow map light 0 1024^2","objects (3)","shadow volume light 1' "$LOG/stdout" ||
    die "lit.json's passes: $(grep -o '"passes":[^]]*]' "$LOG/stdout")"
oiiotool --info -v lit.exr | grep -q 'ibl:passes' || die "lit.exr has no ibl:passes"
expect_ok "$IBL" render good.json plain.exr --json --quiet
grep -q '"passes":\["objects (3)","background","resolve 2x2"\]' "$LOG/stdout" ||
    die "a scene without lights drew: $(grep -o '"passes":[^]]*]' "$LOG/stdout")"
ok "shadow passes only where a light asks for them"
expect_error 1 "lights: the reference renderer" "$IBL" render lit.json new.exr --reference
scene veil.json '{"glass": {"type": "flat", "opacity": 0.5}}' '[{"shape": "sphere", "material": "glass"}]'
expect_error 1 "materials.glass.opacity: the reference renderer" "$IBL" render veil.json new.exr --reference
scene nosun.json "$MATS" "$OBJS" ', "lights": [{"type": "directional", "sun": "auto"}]'
expect_error 1 "probe.exr has no sun" "$IBL" render nosun.json new.exr
sed 's/"probe.exr"/"sky.exr"/' nosun.json > sun.json
expect_ok "$IBL" render sun.json sun.exr --json --quiet
grep -q '"sun":{"direction":\[' "$LOG/stdout" || die "--json has no sun: $(head -c 300 "$LOG/stdout")"
ok "the probe's sun as a light"
expect_ok "$IBL" render good.json new.exr --show-volumes --quiet
expect_ok "$IBL" render good.json new.exr --show-volumes
grep -q 'no light has "shadow": "volume"' "$LOG/stderr" || die "--show-volumes without volumes passed silently"
rm -f new.exr

step "ibl lightmap: bakes the diffuse objects, writes a scene that reads them"
expect_ok "$IBL" lightmap lit.json maps --size 32 --samples 64 --json
expect_file maps/lightmap_2.exr
expect_file maps/lit.json
grep -q '"object":2' "$LOG/stdout" || die "lightmap --json: $(head -c 300 "$LOG/stdout")"
oiiotool --info -v maps/lightmap_2.exr | grep -q 'ibl:lightmapCharts: "1"' || die "lightmap_2.exr has no chart count"
expect_ok "$IBL" render maps/lit.json lm.exr --json --quiet
grep -q '"readers":\[[^]]*"white"' "$LOG/stdout" && die "the light-mapped material still reads a map"
ok "the light-mapped scene renders without the diffuse maps"
scene badlm.json "$MATS" '[{"shape": "cube", "material": "metal", "lightmap": "maps/lightmap_2.exr"}]'
expect_error 1 "only an object with a 'diffuse' material reads a light map" "$IBL" render badlm.json new.exr
scene otherlm.json "$MATS" '[{"shape": "cube", "material": "white", "lightmap": "maps/lightmap_2.exr"}]'
expect_error 1 "was not baked for this object (1 charts, the object has 6" "$IBL" render otherlm.json new.exr
expect_ok "$IBL" render maps/lit.json lm_nearest.exr --lightmap-filter nearest --quiet
expect_error 2 "--lightmap-filter: unknown filter 'cubic'" "$IBL" render maps/lit.json new.exr --lightmap-filter cubic
expect_error 2 "--objects" "$IBL" lightmap lit.json maps2 --objects 0
expect_ok "$IBL" lightmap --help
# An unoccluded upward plane's irradiance is pi Lo of a white Lambertian
# surface facing up: the reference quadrature's, with the sun as a light
# ("sun": "auto": the light plus the probe without its sun) and without.
cat > lmplane.json <<JSON
{"probe": {"path": "sky.exr", "from": "latlong"},
 "camera": {"position": [0, 3, 4], "target": [0, 0, 0], "fov_y": 30},
 "image": {"width": 48, "height": 32, "samples": 1},
 "materials": {"white": {"type": "diffuse", "albedo": [1, 1, 1]}},
 "objects": [{"shape": "plane", "size": 2, "material": "white"}]}
JSON
sed 's/"objects"/"lights": [{"type": "directional", "sun": "auto"}], "objects"/' lmplane.json > lmsun.json
expect_ok "$IBL" integrate sky.exr --brdf lambert --method reference --normal 0,1,0 --json --quiet
want=$(grep -o '"value":\[[^]]*\]' "$LOG/stdout" | tr -d '"value:[]')
for s in lmplane lmsun; do
    expect_ok "$IBL" lightmap $s.json lm_$s --size 16 --samples 256 --quiet
    got=$(oiiotool --stats lm_$s/lightmap_0.exr | awk '/Stats Avg/ {print $3","$4","$5}')
    awk -v g="$got" -v w="$want" 'BEGIN { split(g, a, ","); split(w, b, ",");
        for (c = 1; c <= 3; ++c) { e = a[c] / (3.14159265358979 * b[c]) - 1; if (e < -0.01 || e > 0.01) exit 1 } }' ||
        die "$s: plane irradiance $got, want pi x ($want)"
done
ok "a light-mapped plane's irradiance is pi Lo of the reference, with the sun as a light and without"

step "--help"
expect_ok "$IBL" render --help
grep -q -- "--aov" "$LOG/stdout" || die "render --help does not list --aov"
finish
