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
grep -q '"directions": 32' "$LOG/stdout" || die "directions"
grep -q '"kernel": "phong"' "$LOG/stdout" || die "kernel"
ok "report rms $rms"

step "usage errors"
expect_error 2 "not implemented" "$IBL" filter c.exr m.exr --kernel ggx --mips 6
expect_error 2 "kernel" "$IBL" filter c.exr m.exr --kernel blur
expect_error 2 "--roughness" "$IBL" filter c.exr m.exr --kernel phong --roughness 0.3
expect_error 2 "--roughness" "$IBL" filter c.exr m.exr --kernel ggx --roughness 2
expect_error 2 "--method" "$IBL" filter c.exr m.exr --kernel ggx --method slow
expect_error 1 "missing.exr" "$IBL" filter missing.exr m.exr --kernel irradiance
finish
