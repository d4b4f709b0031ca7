# ibl filter: white furnace through the command line (irradiance of a
# constant 0.5 is pi/2: its L00 is sqrt(4 pi) pi / 2), the --report line, the
# metadata, and usage errors.
source "$(dirname "$0")/lib.sh"

step "irradiance of a constant 0.5: L00 of the result = sqrt(4 pi) pi 0.5"
expect_ok "$IBL" synth constant c.exr --value 0.5 --size 64 --quiet
expect_ok "$IBL" filter c.exr irr.exr --kernel irradiance --size 8 --quiet
expect_file irr.exr
expect_ok "$IBL" sh irr.exr --order 0 --json
l00=$(grep -o '"coefficients":\[\[[-+0-9.eE]*' "$LOG/stdout" | sed 's/.*\[\[//')
want=$(awk 'BEGIN { pi = atan2(0, -1); printf "%.12g", sqrt(4 * pi) * pi * 0.5 }')
near "$l00" "$want" 1e-5 || die "L00 = $l00, want $want"
ok "L00 = $l00 (closed form $want)"

step "metadata names kernel, parameter and method"
expect_ok "$IBL" filter c.exr ggx.exr --kernel ggx --roughness 0.5 --size 8 --method reference --quiet
expect_ok "$IBL" info ggx.exr
grep -q 'ibl:filterKernel = ggx' "$LOG/stdout" || die "no kernel in metadata"
grep -q 'ibl:filterParameter = p=0.5' "$LOG/stdout" || die "no parameter in metadata"
grep -q 'ibl:filterMethod = reference' "$LOG/stdout" || die "no method in metadata"
ok "metadata"

step "--report prints one JSON line with the error against the reference"
expect_ok "$IBL" filter c.exr ph.exr --kernel phong --exponent 16 --size 8 --report --quiet
[ "$(wc -l <"$LOG/stdout")" -eq 1 ] || die "report is not one line"
rms=$(grep -o '"rms_rel_error": [-+0-9.eE]*' "$LOG/stdout" | sed 's/.*: //')
near "$rms" 0 0 1e-5 || die "rms_rel_error $rms on a constant probe"
grep -q '"directions": 384' "$LOG/stdout" || die "directions (an 8^2 cube: every one of its 384 texels)"
grep -q '"sampling": "every texel"' "$LOG/stdout" || die "sampling"
grep -q '"max_channel_rel_error"' "$LOG/stdout" || die "max_channel_rel_error"
grep -q '"kernel": "phong"' "$LOG/stdout" || die "kernel"
ok "report rms $rms"

step "--mips: one multi-part EXR, a part per level, sizes N >> k"
expect_ok "$IBL" filter c.exr chain.exr --kernel ggx --mips 4 --size 16 --report --quiet
[ "$(wc -l <"$LOG/stdout")" -eq 4 ] || die "--report with --mips 4 is not 4 lines"
for k in 0 1 2 3; do grep -q "\"mip_level\": $k," "$LOG/stdout" || die "no report line for level $k"; done
ok "one report line per level"
timeout "$TIMEOUT" oiiotool --info -v chain.exr >"$LOG/stdout" 2>&1 || die "oiiotool cannot read chain.exr"
grep -q '4 subimages: 16x96 \[f,f,f\], 8x48 \[f,f,f\], 4x24 \[f,f,f\], 2x12 \[f,f,f\]' "$LOG/stdout" ||
    die "chain.exr is not 4 parts of 16, 8, 4, 2"
grep -q 'ibl:mipLevels: "4"' "$LOG/stdout" && grep -q 'ibl:mipMapping: "linear"' "$LOG/stdout" || die "chain metadata"
ok "4 parts 16x96 .. 2x12, ibl:mipLevels, ibl:mipMapping"

step "--mips with %d: one file per level, each a constant 0.5 (integral 2 pi), level metadata"
expect_ok "$IBL" filter c.exr "lv_%d.exr" --kernel phong --mips 3 --size 8 --mip-mapping filament --quiet
for k in 0 1 2; do expect_integral lv_$k.exr "$(awk 'BEGIN { v = 2 * atan2(0, -1); printf "%.12g %.12g %.12g", v, v, v }')" 1e-5; done
[ ! -e lv_3.exr ] || die "a fourth level was written"
expect_ok "$IBL" info lv_2.exr
grep -q 'ibl:mipLevel = 2' "$LOG/stdout" || die "no ibl:mipLevel in lv_2.exr"
grep -q 'ibl:roughness = 1$' "$LOG/stdout" || die "level 2 of 3 is not roughness 1"
grep -q 'ibl:mipMapping = filament' "$LOG/stdout" || die "no ibl:mipMapping"
ok "lv_0..2, level 2 roughness 1, mapping filament"

step "chrome of a constant probe: no lights, only the gradient: integral 2 pi (sky + ground)"
expect_ok "$IBL" filter c.exr chrome.exr --kernel chrome --size 8 --sky 0.3,0.4,0.6 --ground 0.1 --report --quiet
grep -q '"kernel": "chrome"' "$LOG/stdout" || die "chrome report"
expect_integral chrome.exr "$(awk 'BEGIN { p = 2 * atan2(0, -1); printf "%.12g %.12g %.12g", p * 0.4, p * 0.5, p * 0.7 }')" 1e-3
expect_ok "$IBL" info chrome.exr
grep -q 'ibl:filterParameter = k=8 threshold=8 sky=0.3,0.4,0.6 ground=0.1,0.1,0.1 width=15' "$LOG/stdout" ||
    die "chrome parameters not in the metadata"
ok "chrome metadata"

step "chrome of a sun over a sky: the sun's energy (2 pi (1 - cos 2 deg) 1000) in the blotch, the sky gone"
expect_ok "$IBL" synth cap sun.exr --direction 0.3,1,0.2 --half-angle 2 --radiance 1000 --sky 0.2 --size 256 --quiet
expect_ok "$IBL" filter sun.exr sunchrome.exr --kernel chrome --size 16 --quiet
expect_integral sunchrome.exr "$(awk 'BEGIN { p = atan2(0, -1); v = 2 * p * (1 - cos(2 * p / 180)) * 1000; printf "%.12g %.12g %.12g", v, v, v }')" 2e-2

step "--tiled: one tiled MIP-mapped EXR whose levels are the multi-part chain's"
oiiotool --pattern noise:type=uniform:min=0.5:max=2 64x32 3 -d float -o tnoise.exr >/dev/null || die "oiiotool noise"
expect_ok "$IBL" filter tnoise.exr tiled.exr --kernel ggx --mips 3 --size 16 --tiled -q
expect_ok "$IBL" filter tnoise.exr parts.exr --kernel ggx --mips 3 --size 16 -q
run exrheader tiled.exr
[ $RC -eq 0 ] || die "exrheader cannot read tiled.exr"
grep -q "tiles (type tiledesc)" "$LOG/stdout" || die "exrheader: no tiledesc"
grep -q "^    mip-map" "$LOG/stdout" || die "exrheader: the level mode is not mip-map"
grep -q "level sizes rounded down" "$LOG/stdout" || die "exrheader: the rounding mode is not round down"
grep -q "envmap (type envmap): cube-face map" "$LOG/stdout" || die "exrheader: no envmap cube"
grep -q "ibl:mipTail" "$LOG/stdout" || die "exrheader: no ibl:mipTail"
ok "exrheader tiled.exr: tiledesc mip-map round down, envmap cube, ibl:mipTail"
for k in 0 1 2; do
    timeout "$TIMEOUT" oiiotool tiled.exr --selectmip "$k" parts.exr --subimage "$k" --fail 0 --diff >"$LOG/stdout" 2>&1 ||
        die "level $k of tiled.exr differs from part $k of parts.exr: $(grep -E 'Max error' "$LOG/stdout")"
done
ok "oiiotool: MIP levels 0..2 of tiled.exr = parts 0..2 of parts.exr (--fail 0)"
j=$(info_json tiled.exr --level 4)
grep -q '"level":4' "$j" || die "info --level 4 of tiled.exr: which level is not said"
grep -q '"width":1,"height":6' "$j" || die "info --level 4 of tiled.exr: not the 1 x 6 level"
expect_ok "$IBL" convert parts.exr part2.exr --to vstrip --part 2 -q
expect_same_integral part2.exr tiled.exr 1e-5 --level 4
expect_ok "$IBL" info tiled.exr --level 2
grep -q "^levels: *7 (this is level 2" "$LOG/stdout" || die "info tiled.exr: no level list"
grep -q "ibl:roughness = 1" "$LOG/stdout" || die "info tiled.exr --level 2: not level 2's roughness"
ok "info tiled.exr: 7 levels, level 2's roughness, level 4 (1 x 6, the face means) keeps the integral"
expect_ok "$IBL" convert tnoise.exr box.exr --to latlong --size 32 --tiled -q
run exrheader box.exr
grep -q "envmap (type envmap): latitude-longitude map" "$LOG/stdout" || die "exrheader box.exr: no envmap latlong"
expect_same_integral box.exr box.exr 1e-5 --level 4
ok "convert --tiled: a latlong pyramid whose 2 x 1 level keeps the integral of level 0"
expect_error 1 "mip level 3 is 12 x 72, but OpenEXR's ROUND_DOWN level 3 of 100 x 600 is 12 x 75" \
    "$IBL" filter tnoise.exr odd.exr --kernel ggx --mips 4 --size 100 --tiled -q
expect_error 2 "--tiled applies only to EXR outputs" "$IBL" filter tnoise.exr t.ktx2 --kernel ggx --mips 3 --tiled
expect_error 2 "--tiled: a tiled MIP-mapped EXR holds a latlong or a vstrip" "$IBL" convert tnoise.exr t.exr --to hcross --tiled
expect_error 2 "--tiled writes every level into one file" "$IBL" filter tnoise.exr "t%d.exr" --kernel ggx --mips 3 --tiled

step "usage errors"
expect_error 2 "--threshold" "$IBL" filter c.exr m.exr --kernel ggx --threshold 4
expect_error 2 "--threshold" "$IBL" filter c.exr m.exr --kernel chrome --threshold 0
expect_error 2 "--sky" "$IBL" filter c.exr m.exr --kernel phong --sky 1
expect_error 2 "--horizon-width" "$IBL" filter c.exr m.exr --kernel chrome --horizon-width 100
expect_error 2 "chrome" "$IBL" filter c.exr m.exr --kernel chrome --mips 3
expect_error 2 "--mips" "$IBL" filter c.exr m.exr --kernel ggx --mips 0 --size 16
expect_error 2 "at most 5 levels" "$IBL" filter c.exr m.exr --kernel ggx --mips 6 --size 16
expect_error 2 "--mip-mapping" "$IBL" filter c.exr m.exr --kernel ggx --mips 3 --mip-mapping cubic
expect_error 2 "--mip-mapping" "$IBL" filter c.exr m.exr --kernel ggx --mip-mapping linear
expect_error 2 "irradiance" "$IBL" filter c.exr m.exr --kernel irradiance --mips 3
expect_error 2 "--roughness" "$IBL" filter c.exr m.exr --kernel ggx --mips 3 --roughness 0.5
expect_error 2 "%d" "$IBL" filter c.exr m.png --kernel ggx --mips 3
expect_error 2 "kernel" "$IBL" filter c.exr m.exr --kernel blur
expect_error 2 "--roughness" "$IBL" filter c.exr m.exr --kernel phong --roughness 0.3
expect_error 2 "--roughness" "$IBL" filter c.exr m.exr --kernel ggx --roughness 2
expect_error 2 "--method" "$IBL" filter c.exr m.exr --kernel ggx --method slow
expect_error 1 "missing.exr" "$IBL" filter missing.exr m.exr --kernel irradiance
finish
