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
