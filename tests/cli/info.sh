# ibl info: human-readable and JSON reports, layout detection and how it was
# decided, statistics of known probes, and files with NaN still reported.
source "$(dirname "$0")/lib.sh"

PI4=12.566370614359172

step "inputs (oiiotool)"
make_constant grey.exr 64x32 0.5
oiiotool --pattern constant:color=nan,nan,nan 1x1 3 --pattern constant:color=0.5,0.5,0.5 64x32 3 \
    --paste +12+7 -d float -o nan.exr || die "oiiotool could not make nan.exr"
make_constant square.exr 32x32 1
ok "inputs made"

step "human-readable report"
expect_ok "$IBL" info grey.exr
for word in layout latlong "aspect ratio 2:1" 64x32 integral NaN "dynamic range" brightest azimuth elevation "solid angle"; do
    grep -qi -- "$word" "$LOG/stdout" || die "ibl info does not report '$word'"
done
ok "reports layout, size, statistics, bad values, brightest region"

step "JSON report"
j=$(info_json grey.exr)
[ "$(wc -l <"$j")" -eq 1 ] || die "--json is not one line"
for key in file format layout layoutSource width height channels min max mean integral luminanceIntegral \
    solidAngleSum nan inf negative denormal dynamicRange brightest direction latlongUv azimuthDeg elevationDeg \
    solidAngleSr; do
    grep -q "\"$key\":" "$j" || die "--json has no key $key"
done
ok "has every key"
if command -v jq >/dev/null; then jq -e . "$j" >/dev/null || die "--json is not valid JSON"; ok "valid JSON (jq)"; fi
[ "$(json_number "$j" width)" = 64 ] || die "width is not 64"
near "$(json_number "$j" solidAngleSum)" $PI4 1e-6 || die "solid angles do not sum to 4 pi"
ok "solid angles sum to 4 pi"
expect_integral grey.exr "$(awk -v p=$PI4 -v OFMT=%.15g 'BEGIN { print 0.5 * p, 0.5 * p, 0.5 * p }')" 1e-6

step "a file with NaN is reported, not refused"
j=$(info_json nan.exr)
[ "$(json_number "$j" nan)" = 3 ] || die "nan.exr: expected 3 NaN values, got $(json_number "$j" nan)"
grep -q '"firstNonFinite":\[12,7\]' "$j" || die "nan.exr: first NaN not at (12, 7)"
ok "3 NaN at (12, 7)"
expect_ok "$IBL" info nan.exr
grep -q "3 NaN" "$LOG/stdout" || die "human report does not say 3 NaN"
ok "human report says 3 NaN"

step "--from overrides detection; a square image needs it"
j=$(info_json square.exr --from octahedral)
grep -q '"layout":"octahedral"' "$j" || die "--from octahedral not used"
grep -q '"layoutSource":"given with --from"' "$j" || die "layoutSource does not say --from"
ok "square.exr read as octahedral with --from"
expect_integral square.exr "$PI4 $PI4 $PI4" 1e-6 --from octahedral
expect_integral square.exr "$PI4 $PI4 $PI4" 1e-6 --from sphere

step "the layout written by convert is read back (ibl:layout attribute)"
expect_ok "$IBL" convert grey.exr grey_angular.exr --to angular
j=$(info_json grey_angular.exr)
grep -q '"layout":"angular"' "$j" || die "grey_angular.exr not detected as angular"
grep -q '"ibl:source":"grey.exr"' "$j" || die "ibl:source metadata missing"
grep -q '"ibl:commandLine":"ibl convert grey.exr grey_angular.exr --to angular"' "$j" || die "ibl:commandLine missing or wrong"
ok "detected as angular from its attributes; ibl:source and ibl:commandLine present"

step "brightest region of a cap: direction, latlong (u, v), azimuth/elevation, solid angle"
expect_ok "$IBL" synth cap cap.exr --direction 1,0,0 --half-angle 20 --radiance 10 --size 256
j=$(info_json cap.exr)
read -r dx dy dz <<<"$(json_array "$j" direction)"
near "$dx" 1 1e-3 && near "$dy" 0 0 1e-3 && near "$dz" 0 0 1e-3 || die "cap at +X: brightest direction ($dx, $dy, $dz)"
read -r u v <<<"$(json_array "$j" latlongUv)"
near "$u" 0.25 0 1e-3 && near "$v" 0.5 0 1e-3 || die "cap at +X: latlong (u, v) = ($u, $v), expected (0.25, 0.5)"
near "$(json_number "$j" azimuthDeg)" 90 0 0.1 && near "$(json_number "$j" elevationDeg)" 0 0 0.1 ||
    die "cap at +X: azimuth $(json_number "$j" azimuthDeg), elevation $(json_number "$j" elevationDeg)"
near "$(json_number "$j" solidAngleSr)" "$(awk -v OFMT=%.15g 'BEGIN { print 2 * 3.141592653589793 * (1 - cos(20 * 3.141592653589793 / 180)) }')" 0.05 ||
    die "cap of 20 degrees: solid angle $(json_number "$j" solidAngleSr) sr"
ok "(1, 0, 0) = latlong (0.25, 0.5) = azimuth 90, elevation 0; 0.379 sr"
expect_ok "$IBL" convert cap.exr cap_yaw90.exr --to latlong --rotate 90,0,0
read -r dx dy dz <<<"$(json_array "$(info_json cap_yaw90.exr)" direction)"
near "$dx" 0 0 1e-3 && near "$dz" -1 1e-3 || die "yaw 90 should move +X to -Z, got ($dx, $dy, $dz)"
ok "yaw 90 moves the cap from +X to -Z"
expect_ok "$IBL" convert cap.exr cap_up.exr --to hcross --rotate 0,0,90
read -r dx dy dz <<<"$(json_array "$(info_json cap_up.exr)" direction)"
near "$dy" 1 1e-3 || die "roll 90 should move +X to +Y, got ($dx, $dy, $dz)"
ok "roll 90 moves the cap from +X to +Y (read back from an hcross)"

step "multi-part inputs: info lists every part, --part reads one, a missing part is an error"
expect_ok "$IBL" synth sunsky parts_src.exr --size 64
expect_ok "$IBL" filter parts_src.exr chain.exr --kernel ggx --size 16 --mips 4
expect_ok "$IBL" info chain.exr
grep -q "^parts: *4" "$LOG/stdout" || die "info does not list the 4 parts"
grep -q "part 2 .*4 x 24" "$LOG/stdout" || die "info does not give part 2's size"
grep -q "read part 0 of its 4 parts" "$LOG/stderr" || die "reading a multi-part file as part 0 passes without a word"
expect_ok "$IBL" info chain.exr --part 2 --json
grep -q '"part":2' "$LOG/stdout" || die "info --part 2 --json does not say which part"
grep -q '"width":4' "$LOG/stdout" || die "info --part 2 did not read part 2"
expect_ok "$IBL" convert chain.exr level2.exr --to vstrip --part 2
expect_ok "$IBL" info level2.exr --json
grep -q '"width":4' "$LOG/stdout" || die "convert --part 2 did not read part 2"
rm -f level2.exr
expect_ok "$IBL" filter chain.exr level1.exr --kernel ggx --roughness 0.5 --level 1 --quiet
expect_ok "$IBL" info level1.exr --json
grep -q '"width":8' "$LOG/stdout" || die "filter --level 1 did not read level 1"
rm -f level1.exr
expect_error 1 "chain.exr: has 4 parts (0..3), no part 9" "$IBL" convert chain.exr out.exr --to vstrip --part 9

finish
