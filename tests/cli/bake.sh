# ibl bake (issue 13): every engine's files exist with the declared sizes
# and formats (read back by independent readers: the containers' headers by
# their specifications, KTX 2 by ktx-parse, EXR and PNG by oiiotool), the
# manifest lists exactly the files written, the GGX levels are the bytes
# `ibl filter --mips` writes for the same parameters, the batch form
# resumes (a finished probe is skipped, a failed one redone), --only runs
# one entry, a bad probe is one line and the others complete, a misspelt
# engine gets the nearest name. Small sizes: a few seconds.
TESTS=$(cd "$(dirname "$0")/.." && pwd)  # before lib.sh changes folder
source "$(dirname "$0")/lib.sh"

u32le() { od -An -tu4 -j "$2" -N4 "$1" | tr -d ' '; }
# json_eval FILE EXPR: node evaluates EXPR with m = the parsed FILE.
json_eval() { node -e "const m = JSON.parse(require('fs').readFileSync(process.argv[1], 'utf8')); console.log($2)" "$1"; }
command -v node >/dev/null || die "node is needed (JSON of the manifests)"

step "inputs"
oiiotool --pattern noise:type=uniform:min=0.5:max=2 64x32 3 -d float -o in.exr >/dev/null || die "oiiotool noise"
make_constant c.exr 64x32 0.5

# expect_manifest_matches DIR: every file the manifest lists exists, and the
# folder holds nothing else (besides manifest.json).
expect_manifest_matches() {
    local listed present
    listed=$(json_eval "$1/manifest.json" "m.products.flatMap(p => p.files).sort().join('\n')")
    present=$(cd "$1" && find . -type f ! -name manifest.json -printf '%P\n' | sort)
    [ -n "$listed" ] || die "$1/manifest.json lists no files"
    [ "$listed" = "$present" ] || die "$1: the manifest's files differ from the folder's: $(diff <(echo "$listed") <(echo "$present") | head -4 | tr '\n' ' ')"
    ok "$1: the manifest lists exactly the $(echo "$listed" | wc -l) files written"
}

step "filament: KTX 1 cubes (R11F_G11F_B10F), sh.json, DFG"
expect_ok "$IBL" bake in.exr --for filament fil --size 16 --skybox-size 8 --dfg-size 8 --measure -q
for f in fil/skybox.ktx fil/ibl.ktx fil/dfg.ktx fil/sh.json; do expect_file "$f"; done
# KTX 1 header: glInternalFormat @28, pixelWidth @36, numberOfFaces @52, numberOfMipmapLevels @56
[ "$(u32le fil/ibl.ktx 28)" = $((0x8C3A)) ] || die "ibl.ktx: glInternalFormat $(u32le fil/ibl.ktx 28), expected GL_R11F_G11F_B10F"
[ "$(u32le fil/ibl.ktx 36)" = 16 ] && [ "$(u32le fil/ibl.ktx 52)" = 6 ] && [ "$(u32le fil/ibl.ktx 56)" = 5 ] ||
    die "ibl.ktx: width $(u32le fil/ibl.ktx 36), faces $(u32le fil/ibl.ktx 52), levels $(u32le fil/ibl.ktx 56); expected 16, 6, 5"
[ "$(u32le fil/skybox.ktx 36)" = 8 ] && [ "$(u32le fil/skybox.ktx 56)" = 1 ] || die "skybox.ktx is not one 8 x 8 level"
grep -qa "ibl:roughness\[4\]" fil/ibl.ktx || die "ibl.ktx: no per-level roughness"
grep -qa "sh" fil/ibl.ktx || die "ibl.ktx: no sh key"
ok "ibl.ktx R11F_G11F_B10F 16, 6 faces, 5 levels (1 + log2 16); skybox.ktx 8, one level"
[ "$(json_eval fil/manifest.json "m.products.find(p => p.product == 'specular').mipMapping")" = filament ] ||
    die "filament: the manifest's mapping is not filament"
[ "$(json_eval fil/manifest.json "m.products.find(p => p.product == 'specular').errors.length")" = 5 ] ||
    die "filament: the manifest has not 5 measured levels"
[ "$(json_eval fil/sh.json "m.format")" = filament-sh-shader ] || die "fil/sh.json is not the filament form"
ok "manifest: mapping filament, 5 measured levels; sh.json filament form"
expect_manifest_matches fil

step "three: KTX 2 RGBA16F cube read by ktx-parse, LightProbe SH"
expect_ok "$IBL" bake in.exr --for three thr --skybox-size 16 -q
KTX_PARSE=${IBL_KTX_PARSE:-/usr/local/lib/ibl-node/node_modules/ktx-parse/dist/index.mjs}
if [ -f "$KTX_PARSE" ]; then
    mkdir -p thr_levels
    node "$TESTS/ktx2_dump.mjs" "$KTX_PARSE" thr/skybox.ktx2 thr_levels >"$LOG/ktx.json" || die "ktx-parse cannot read thr/skybox.ktx2"
    [ "$(json_number "$LOG/ktx.json" vkFormat)" = 97 ] && [ "$(json_number "$LOG/ktx.json" pixelWidth)" = 16 ] &&
        [ "$(json_number "$LOG/ktx.json" faceCount)" = 6 ] && [ "$(json_number "$LOG/ktx.json" levelCount)" = 1 ] ||
        die "thr/skybox.ktx2: $(head -c 200 "$LOG/ktx.json")"
    ok "skybox.ktx2: R16G16B16A16_SFLOAT, 16 x 16, 6 faces, 1 level (ktx-parse)"
else
    echo "   SKIPPED: ktx-parse is missing ($KTX_PARSE; make setup installs it): the KTX 2 read-back"
    # the header by the specification instead
    [ "$(u32le thr/skybox.ktx2 12)" = 97 ] && [ "$(u32le thr/skybox.ktx2 20)" = 16 ] && [ "$(u32le thr/skybox.ktx2 36)" = 6 ] ||
        die "thr/skybox.ktx2: not an RGBA16F 16 x 16 cube"
    ok "skybox.ktx2 header: vkFormat 97, 16, 6 faces"
fi
[ "$(json_eval thr/sh.json "m.type + ' ' + m.sh.length")" = "LightProbe 27" ] || die "thr/sh.json is not a LightProbe of 27 numbers"
expect_manifest_matches thr

step "gltf: EXT_lights_image_based document, RGBD PNG faces, 16-bit DFG"
expect_ok "$IBL" bake in.exr --for gltf gl --size 32 --dfg-size 8 -q
[ "$(ls gl/specular_*_*.png | wc -l)" = 12 ] || die "gltf: expected 2 levels x 6 faces of PNG"
oiiotool --info -v gl/specular_0_px.png >"$LOG/info" 2>&1 || die "oiiotool cannot read specular_0_px.png"
grep -q "32 x  *32, 4 channel, uint8 png" "$LOG/info" || die "specular_0_px.png: $(head -1 "$LOG/info")"
oiiotool --info gl/specular_1_nz.png | grep -q "16 x  *16, 4 channel, uint8" || die "specular_1_nz.png is not 16 x 16 RGBA8"
oiiotool --info gl/lut_ggx.png | grep -q "8 x  *8, 3 channel, uint16" || die "lut_ggx.png is not 8 x 8 16-bit"
ok "12 RGBA8 faces (32 and 16), lut_ggx.png 8 x 8 16-bit"
[ "$(json_eval gl/ibl.gltf "m.extensions.EXT_lights_image_based.lights[0].specularImages.map(l => l.length).join(',')")" = "6,6" ] ||
    die "ibl.gltf: specularImages is not 2 x 6"
[ "$(json_eval gl/ibl.gltf "m.extensions.EXT_lights_image_based.lights[0].specularImageSize")" = 32 ] || die "ibl.gltf: specularImageSize"
[ "$(json_eval gl/ibl.gltf "m.images.every(i => require('fs').existsSync('gl/' + i.uri))")" = true ] ||
    die "ibl.gltf names an image that is not there"
ok "ibl.gltf: 2 x 6 specularImages, size 32, every image uri exists"
# the RGBD of a constant 0.5: D = floor(255 / 0.5) clamped = 255 -> alpha 1, rgb = 0.5^(1/2.2) = 0.7297 -> byte 186
expect_ok "$IBL" bake c.exr --for gltf glc --size 16 -q
oiiotool glc/specular_0_pz.png --printstats >"$LOG/stats" 2>&1 || die "oiiotool --printstats"
grep -qE "Min: *186 186 186 255 " "$LOG/stats" && grep -qE "Max: *186 186 186 255 " "$LOG/stats" ||
    die "RGBD of 0.5 is not (186, 186, 186, 255): $(grep -E 'Min|Max' "$LOG/stats" | tr '\n' ' ')"
ok "RGBD of a constant 0.5: bytes (186, 186, 186, 255), Babylon's toRGBD"
# irradianceCoefficients of a constant L: g0 = pi L sqrt(4 pi), the rest 0
g0=$(json_eval glc/ibl.gltf "m.extensions.EXT_lights_image_based.lights[0].irradianceCoefficients[0][0]")
g3=$(json_eval glc/ibl.gltf "m.extensions.EXT_lights_image_based.lights[0].irradianceCoefficients[3][1]")
near "$g0" "$(awk 'BEGIN { pi = atan2(0, -1); print pi * 0.5 * sqrt(4 * pi) }')" 1e-5 && near "$g3" 0 0 1e-6 ||
    die "constant 0.5: irradianceCoefficients g0 = $g0 (want pi 0.5 sqrt(4 pi)), g3 = $g3"
ok "constant 0.5: g0 = $g0 = pi L sqrt(4 pi), g3 = $g3"
expect_manifest_matches gl

step "unity: DDS of 7 levels (Unity's mapping) equals ibl filter's bytes; latlong skybox"
expect_ok "$IBL" bake in.exr --for unity un --size 64 --skybox-size 64 -q
[ "$(head -c 4 un/specular.dds)" = "DDS " ] && [ "$(u32le un/specular.dds 28)" = 7 ] && [ "$(u32le un/specular.dds 16)" = 64 ] ||
    die "un/specular.dds: not a DDS of 7 levels at 64"
expect_ok "$IBL" filter in.exr ref_unity.dds --kernel ggx --mips 7 --size 64 --mip-mapping unity -q
cmp -s un/specular.dds ref_unity.dds || die "un/specular.dds differs from ibl filter --mips 7 --mip-mapping unity"
ok "specular.dds = ibl filter --mips 7 --size 64 --mip-mapping unity, byte for byte"
oiiotool --info un/skybox.exr | grep -q "64 x  *32, 3 channel, half" || die "un/skybox.exr is not a 64 x 32 half latlong"
grep -qa "unity" un/skybox.exr || die "un/skybox.exr: no ibl:toConvention unity"
[ "$(json_eval un/sh.json "m.format")" = unity-sh-constants ] || die "un/sh.json is not Unity's constants"
ok "skybox.exr 64 x 32 half (unity preset), sh.json Unity's constants"
expect_manifest_matches un

step "generic: EXR vstrips; every GGX level bit-identical to ibl filter --mips"
expect_ok "$IBL" bake in.exr --for generic gen --size 16 --skybox-size 8 --irradiance-size 8 --dfg-size 8 -q
oiiotool --info -v gen/specular.exr | grep -q "5 subimages: 16x96 \[f,f,f\], 8x48 \[f,f,f\], 4x24 \[f,f,f\], 2x12 \[f,f,f\], 1x6 \[f,f,f\]" ||
    die "gen/specular.exr: $(oiiotool --info gen/specular.exr)"
oiiotool --info gen/irradiance.exr | grep -q "8 x  *48" || die "gen/irradiance.exr is not 8 x 48"
oiiotool --info gen/dfg.exr | grep -q "8 x  *8" || die "gen/dfg.exr is not 8 x 8"
ok "specular.exr 5 parts 16..1, irradiance.exr 8 x 48, dfg.exr 8 x 8"
expect_ok "$IBL" filter in.exr ref_gen.exr --kernel ggx --mips 5 --size 16 -q
for k in 0 1 2 3 4; do
    oiiotool gen/specular.exr --subimage "$k" ref_gen.exr --subimage "$k" --diff --fail 0 >"$LOG/stdout" 2>&1 ||
        die "level $k of gen/specular.exr differs from ibl filter --mips 5: $(grep -E 'Max error' "$LOG/stdout")"
done
ok "5 levels equal ibl filter --mips 5 --size 16 (oiiotool --diff --fail 0)"
# a constant probe: irradiance pi L, skybox L
expect_ok "$IBL" bake c.exr --for generic genc --size 8 --skybox-size 8 --irradiance-size 4 --dfg-size 4 -q
oiiotool genc/irradiance.exr --printstats 2>&1 | grep -qE "Min: *1.5707" || die "irradiance of 0.5 is not pi/2"
ok "constant 0.5: irradiance cube = pi/2"
expect_manifest_matches gen

step "a rebake replaces the manifest last; a bad probe or engine writes nothing"
printf 'not an image' >bad.exr
expect_error 1 "bad.exr" "$IBL" bake bad.exr --for gltf badout -q
[ ! -e badout ] || die "a failed read created badout"
expect_error 2 "did you mean filament" "$IBL" bake in.exr --for filamnet x
expect_error 2 "--for" "$IBL" bake in.exr --for opengl x
expect_error 2 "power of two" "$IBL" bake in.exr --for generic x --size 100
expect_error 2 "--only and --jobs apply with --manifest" "$IBL" bake in.exr --for gltf x --only 1

step "a bake that fails part way leaves no manifest (a batch redoes it)"
expect_ok "$IBL" bake c.exr --for generic g2 --size 4 --skybox-size 4 --irradiance-size 4 --dfg-size 4 -q
[ -s g2/manifest.json ] || die "g2: no manifest"
rm g2/dfg.exr && mkdir g2/dfg.exr  # the last image product cannot be written
run "$IBL" bake c.exr --for generic g2 --size 4 --skybox-size 4 --irradiance-size 4 --dfg-size 4 -q
[ $RC -eq 1 ] && [ "$(wc -l <"$LOG/stderr")" -eq 1 ] && grep -q "dfg.exr" "$LOG/stderr" ||
    die "exit $RC, stderr: $(cat "$LOG/stderr")"
[ ! -e g2/manifest.json ] || die "g2: the earlier manifest survived a failed rebake"
ok "exit 1, one line naming g2/dfg.exr, the earlier manifest removed"

step "sh --format gltf (the same coefficients as the document)"
expect_ok "$IBL" sh c.exr --format gltf --json
g0sh=$(grep -o '"irradianceCoefficients":\[\[[-+0-9.eE]*' "$LOG/stdout" | sed 's/.*\[//')
near "$g0sh" "$g0" 1e-6 || die "ibl sh --format gltf g0 $g0sh, the bake's $g0"
ok "g0 = $g0sh"
expect_error 2 "--irradiance" "$IBL" sh c.exr --format gltf --irradiance

step "batch: a failed probe is reported, the others complete; rerun skips the finished ones"
mkdir -p batch
cp in.exr batch/a.exr
cp c.exr batch/c.exr
printf 'broken' >batch/b.exr
cat >batch/probes.json <<'EOF'
{"probes": [
  {"probe": "a.exr", "for": "gltf", "out": "out/a", "size": 16, "dfg_size": 4},
  {"probe": "b.exr", "for": "generic", "out": "out/b", "size": 8, "skybox_size": 8, "irradiance_size": 4, "dfg_size": 4},
  {"probe": "c.exr", "for": "three", "out": "out/c", "skybox_size": 8}
]}
EOF
run "$IBL" bake --manifest batch/probes.json --jobs 2
[ $RC -eq 1 ] || die "batch with a broken probe: exit $RC (expected 1)"
[ "$(wc -l <"$LOG/stderr")" -eq 1 ] && grep -q "b.exr" "$LOG/stderr" || die "stderr is not one line naming b.exr: $(cat "$LOG/stderr")"
[ -s batch/out/a/manifest.json ] && [ -s batch/out/c/manifest.json ] && [ ! -e batch/out/b/manifest.json ] ||
    die "batch: a and c should be finished, b not"
grep -q "2 baked, 0 skipped, 1 failed" "$LOG/stdout" || die "batch summary: $(tail -1 "$LOG/stdout")"
ok "exit 1, one line on stderr naming b.exr, a and c finished: $(tail -1 "$LOG/stdout")"
before=$(stat -c %Y.%N batch/out/a/manifest.json batch/out/a/specular_0_px.png)
sleep 1.1
cp c.exr batch/b.exr
expect_ok "$IBL" bake --manifest batch/probes.json
grep -q "1 baked, 2 skipped, 0 failed" "$LOG/stdout" || die "rerun: $(tail -1 "$LOG/stdout")"
[ "$(stat -c %Y.%N batch/out/a/manifest.json batch/out/a/specular_0_px.png)" = "$before" ] || die "the finished probe a was rewritten"
[ -s batch/out/b/manifest.json ] || die "rerun did not finish b"
ok "rerun: a and c skipped (mtimes unchanged), b baked"

step "--only N runs one entry (0-based), in this process"
rm -rf batch/out
expect_ok "$IBL" bake --manifest batch/probes.json --only 2 -q
[ -s batch/out/c/manifest.json ] && [ ! -e batch/out/a ] && [ ! -e batch/out/b ] || die "--only 2 did not bake exactly entry 2"
ok "--only 2 baked out/c only"
expect_error 2 "has 3 entries" "$IBL" bake --manifest batch/probes.json --only 3
printf '{"probes": [{"probe": "a.exr", "for": "unty", "out": "x"}]}' >batch/typo.json
expect_error 1 "did you mean unity" "$IBL" bake --manifest batch/typo.json
printf '{"probes": [{"probe": "a.exr", "for": "unity", "out": "x", "sise": 64}]}' >batch/key.json
expect_error 1 "unknown key \"sise\"" "$IBL" bake --manifest batch/key.json

step "--help"
expect_ok "$IBL" bake --help
for opt in --for --size --skybox-size --manifest --only --jobs --threads --measure; do
    grep -q -- "$opt" "$LOG/stdout" || die "ibl bake --help does not mention $opt"
done
ok "bake --help names its options"

finish
