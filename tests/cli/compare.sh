# ibl compare: the table and JSON, exact values on constructed inputs,
# masks, probes in two layouts, the heatmap, --fail-above exit status, and
# one-line errors for sizes, channels and NaN.
source "$(dirname "$0")/lib.sh"

# json_value FILE KEY -> the raw value (number, "string" or null)
json_value() { grep -o "\"$2\":[^,}]*" "$1" | head -n1 | sed 's/^[^:]*://'; }

step "inputs (oiiotool)"
make_constant grey.exr 64x32 0.5
make_constant grey2.exr 64x32 0.75
make_constant small.exr 32x16 0.5
oiiotool --pattern checker:width=4:height=4:color1=0.9,0.8,0.7:color2=0.1,0.2,0.3 64x32 3 -d float -o checker.exr ||
    die "oiiotool could not make checker.exr"
oiiotool checker.exr --blur 5x5 -d float -o checker_blur.exr || die "oiiotool --blur"
oiiotool --pattern constant:color=nan,nan,nan 1x1 3 grey.exr --paste +12+7 -d float -o nan.exr ||
    die "oiiotool could not make nan.exr"
oiiotool grey.exr --ch R,G,B,A=1.0 -d float -o grey_rgba.exr || die "oiiotool could not make grey_rgba.exr"
# the left half differs, the mask covers only the right half (> 12 pixels away)
oiiotool --pattern constant:color=3,3,3 16x32 3 grey.exr --paste +0+0 -d float -o grey_left.exr ||
    die "oiiotool could not make grey_left.exr"
oiiotool --pattern constant:color=1,1,1 32x32 3 --pattern constant:color=0,0,0 64x32 3 --paste +32+0 \
    -d float -o right_mask.exr || die "oiiotool could not make right_mask.exr"
ok "inputs made"

step "identical images: 0, psnr inf, ssim 1, flip 0"
expect_ok "$IBL" compare checker.exr checker.exr --json
cp "$LOG/stdout" same.json
[ "$(wc -l <same.json)" -eq 1 ] || die "--json is not one line"
for key in rmse relmse psnr ssim flip hdrflip mean_abs max_abs over_threshold psnr_peak psnr_ldr pixels; do
    grep -q "\"$key\":" same.json || die "--json has no key $key"
done
ok "has every key"
if command -v jq >/dev/null; then jq -e . same.json >/dev/null || die "--json is not valid JSON"; ok "valid JSON (jq)"; fi
[ "$(json_value same.json rmse)" = 0.0 ] || die "rmse of identical images is $(json_value same.json rmse)"
[ "$(json_value same.json psnr)" = '"inf"' ] || die "psnr of identical images is $(json_value same.json psnr)"
[ "$(json_value same.json ssim)" = 1.0 ] || die "ssim of identical images is $(json_value same.json ssim)"
[ "$(json_value same.json flip)" = 0.0 ] || die "flip of identical images is $(json_value same.json flip)"
[ "$(json_value same.json hdrflip)" = 0.0 ] || die "hdrflip of identical images is $(json_value same.json hdrflip)"
[ "$(json_value same.json pixels)" = 2048 ] || die "pixels is $(json_value same.json pixels)"
ok "rmse 0, psnr \"inf\", ssim 1, flip 0, hdrflip 0 over 2048 pixels"

step "a constant offset: exact rmse, mean and max abs, relmse"
expect_ok "$IBL" compare grey2.exr grey.exr --json
cp "$LOG/stdout" offset.json
near "$(json_value offset.json rmse)" 0.25 1e-12 || die "rmse $(json_value offset.json rmse), expected 0.25"
near "$(json_value offset.json mean_abs)" 0.25 1e-12 || die "mean_abs $(json_value offset.json mean_abs)"
near "$(json_value offset.json max_abs)" 0.25 1e-12 || die "max_abs $(json_value offset.json max_abs)"
near "$(json_value offset.json over_threshold)" 1 1e-12 || die "over_threshold $(json_value offset.json over_threshold)"
# relmse = 0.25^2 / (0.5^2 + 0.01); psnr = 10 log10(0.5^2 / 0.25^2)
near "$(json_value offset.json relmse)" "$(awk 'BEGIN { printf "%.15g", 0.0625 / 0.26 }')" 1e-9 || die "relmse"
near "$(json_value offset.json psnr)" "$(awk 'BEGIN { printf "%.15g", 10 * log(4) / log(10) }')" 1e-9 || die "psnr"
near "$(json_value offset.json psnr_peak)" 0.5 1e-12 || die "psnr_peak"
ok "rmse 0.25, relmse 0.0625/0.26, psnr 6.02 dB (peak 0.5)"

step "the table"
expect_ok "$IBL" compare checker_blur.exr checker.exr
for word in rmse relmse psnr psnr_ldr ssim flip hdrflip mean_abs max_abs over_threshold "pixels per degree" \
    "max of B" exposures; do
    grep -q -- "$word" "$LOG/stdout" || die "the table does not show '$word'"
done
ok "shows every metric with its parameters"

step "FLIP orders blur levels (oiiotool --blur)"
prev=0
for k in 3 5 9; do
    oiiotool checker.exr --blur ${k}x${k} -d float -o blur$k.exr || die "oiiotool --blur $k"
    expect_ok "$IBL" compare blur$k.exr checker.exr --json
    f=$(json_value "$LOG/stdout" flip)
    awk -v a="$f" -v b="$prev" 'BEGIN { exit !(a > b && a <= 1) }' || die "flip $f after $prev is not increasing"
    prev=$f
done
ok "flip increases with the blur ($prev at 9x9)"

step "masks"
expect_ok "$IBL" compare grey_left.exr grey.exr --mask right_mask.exr --json
for key in rmse max_abs flip hdrflip; do
    [ "$(json_value "$LOG/stdout" $key)" = 0.0 ] || die "$key with the mask is $(json_value "$LOG/stdout" $key)"
done
[ "$(json_value "$LOG/stdout" pixels)" = 1024 ] || die "pixels with the mask: $(json_value "$LOG/stdout" pixels)"
ok "differences only outside the mask give 0 over 1024 pixels"
expect_ok "$IBL" compare grey_left.exr grey.exr --mask none --json
awk -v a="$(json_value "$LOG/stdout" rmse)" 'BEGIN { exit !(a > 1) }' || die "rmse without the mask is not > 1"
ok "without the mask the difference counts"
expect_error 1 "mask is 32x16" "$IBL" compare grey.exr grey.exr --mask small.exr
# --mask auto (the default): alpha > 0.5 of the inputs
oiiotool grey_left.exr right_mask.exr --ch R --chappend --chnames R,G,B,A -d float -o left_rgba.exr &&
    oiiotool grey.exr right_mask.exr --ch R --chappend --chnames R,G,B,A -d float -o grey_half_rgba.exr ||
    die "oiiotool could not make the RGBA inputs"
expect_ok "$IBL" compare left_rgba.exr grey_half_rgba.exr --json
[ "$(json_value "$LOG/stdout" rmse)" = 0.0 ] && [ "$(json_value "$LOG/stdout" flip)" = 0.0 ] &&
    [ "$(json_value "$LOG/stdout" pixels)" = 1024 ] || die "--mask auto: $(cat "$LOG/stdout")"
ok "--mask auto uses alpha: 0 over the 1024 opaque pixels"

step "probes in two layouts"
expect_ok "$IBL" synth linear lin.exr --size 128
expect_ok "$IBL" convert lin.exr lin_cube.exr --to hcross --size 32
expect_ok "$IBL" compare lin.exr lin_cube.exr --probe --json
cp "$LOG/stdout" probe.json
[ "$(json_value probe.json rmse)" = 0.0 ] || die "latlong vs its own cube: rmse $(json_value probe.json rmse)"
[ "$(json_value probe.json ssim)" = null ] || die "ssim is not null for --probe"
near "$(json_value probe.json solid_angle_sr)" 12.566370614359172 1e-9 || die "solid angle is not 4 pi"
ok "latlong vs its cube conversion: 0 over 4 pi sr; ssim null"
expect_ok "$IBL" compare lin_cube.exr lin.exr --probe --json
awk -v a="$(json_value "$LOG/stdout" rel_mean_abs)" 'BEGIN { exit !(a < 1e-3) }' ||
    die "cube back to latlong: rel_mean_abs $(json_value "$LOG/stdout" rel_mean_abs)"
ok "cube vs latlong: rel_mean_abs $(json_value "$LOG/stdout" rel_mean_abs) < 0.1%"
oiiotool lin.exr --mulc 1.01 -d float -o lin101.exr || die "oiiotool --mulc"
expect_ok "$IBL" compare lin101.exr lin.exr --probe --json
near "$(json_value "$LOG/stdout" rel_mean_abs)" 0.01 1e-5 || die "rel_mean_abs $(json_value "$LOG/stdout" rel_mean_abs)"
ok "probe * 1.01: relative error 0.01"

step "heatmaps"
expect_ok "$IBL" compare checker_blur.exr checker.exr --heatmap flip.png
expect_file flip.png
w=$(oiiotool --info -v flip.png | grep -o '[0-9]* x *[0-9]*' | head -n1 | awk '{print $1}')
iw=$(oiiotool --info -v checker.exr | grep -o '[0-9]* x *[0-9]*' | head -n1 | awk '{print $1}')
# the canvas is the image's width, at least 360 for the legend (heatmap.cpp kMinWidth)
[ "${w:-0}" = "$((iw > 360 ? iw : 360))" ] || die "flip.png is $w wide (images $iw)"
h=$(oiiotool --info -v flip.png | grep -o '[0-9]* x *[0-9]*' | head -n1 | awk '{print $3}')
[ "${h:-0}" -gt 32 ] || die "flip.png has no legend below the map (height $h)"
ok "flip.png with a legend (height $h)"
expect_ok "$IBL" compare checker_blur.exr checker.exr --heatmap abs.png --heatmap-metric abs --heatmap-max 0.5
expect_file abs.png
ok "abs.png"
expect_ok "$IBL" compare checker_blur.exr checker.exr --heatmap flip_top.png --heatmap-max 0.25
expect_ok oiiotool --info -v flip_top.png
grep -q "ibl:heatmap.*over \[0, 0.25\]" "$LOG/stdout" || die "--heatmap-max is ignored for the FLIP heatmap"
cmp -s flip.png flip_top.png && die "--heatmap-max 0.25 drew the same FLIP heatmap"
ok "--heatmap-max sets the top of the FLIP colour map"
expect_error 2 "--heatmap-metric" "$IBL" compare lin.exr lin_cube.exr --probe --heatmap p.png --heatmap-metric flip
expect_error 2 "checker.exr" "$IBL" compare checker_blur.exr checker.exr --heatmap checker.exr

step "--fail-above"
expect_ok "$IBL" compare grey2.exr grey.exr --fail-above rmse=0.3 --fail-above mean_abs=0.26
expect_error 1 "rmse 0.25 > 0.1" "$IBL" compare grey2.exr grey.exr --fail-above rmse=0.1 --fail-above mean_abs=1 --json
grep -q '"rmse":0.25' "$LOG/stdout" || die "the metrics are not printed before failing"
ok "the JSON is printed before the failure"
expect_error 2 "--fail-above" "$IBL" compare grey2.exr grey.exr --fail-above psnr=3
expect_error 2 "--fail-above" "$IBL" compare grey2.exr grey.exr --fail-above rmse
expect_error 2 "not computed with --probe" "$IBL" compare lin.exr lin.exr --probe --fail-above flip=0.1

step "errors: sizes, channels, NaN"
expect_error 1 "grey.exr is 64x32, small.exr is 32x16" "$IBL" compare grey.exr small.exr
expect_error 1 "grey_rgba.exr has 4 channels, grey.exr has 3" "$IBL" compare grey_rgba.exr grey.exr
expect_error 1 "nan.exr: 3 NaN" "$IBL" compare grey.exr nan.exr
expect_error 1 "nan.exr: 3 NaN" "$IBL" compare nan.exr grey.exr --probe
expect_error 1 "missing.exr" "$IBL" compare missing.exr grey.exr
expect_error 2 "--ppd" "$IBL" compare grey.exr grey.exr --ppd -1

finish
