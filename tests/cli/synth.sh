# ibl synth: every kind, every layout, closed-form integrals, options
# checked against the kind, single numbers as grey.
source "$(dirname "$0")/lib.sh"

PI=3.141592653589793
PI4=12.566370614359172

step "every kind synthesizes (latlong, default size 512)"
expect_ok "$IBL" synth constant k_constant.exr --value 2
expect_ok "$IBL" synth linear k_linear.exr --value 1 --gradient 0.5 --direction 0,0,1
expect_ok "$IBL" synth cap k_cap.exr --direction 0,1,0 --half-angle 30 --radiance 4
expect_ok "$IBL" synth sunsky k_sunsky.exr --direction 1,1,0 --radiance 1000 --sky 0.5,0.7,1
expect_ok "$IBL" synth checker k_checker.exr --cells 16 --value 1
expect_ok "$IBL" synth sh k_sh.exr --sh 1,0,0.5,0
expect_ok "$IBL" synth axes k_axes.exr
for k in constant linear cap sunsky checker sh axes; do
    j=$(info_json k_$k.exr)
    [ "$(json_number "$j" width)" = 512 ] && [ "$(json_number "$j" height)" = 256 ] || die "k_$k.exr is not 512x256"
done
ok "all 512x256"

step "closed-form integrals"
expect_integral k_constant.exr "$(awk -v p=$PI4 -v OFMT=%.15g 'BEGIN { print 2 * p, 2 * p, 2 * p }')" 1e-5
# L = a + b.w: the b.w term integrates to 0.
expect_integral k_linear.exr "$PI4 $PI4 $PI4" 1e-5
# A cap of half-angle t: 2 pi (1 - cos t) c.
expect_integral k_cap.exr "$(awk -v p=$PI -v OFMT=%.15g 'BEGIN { v = 4 * 2 * p * (1 - cos(p / 6)); print v, v, v }')" 1e-3
# SH: only L00 integrates to non-zero: integral = L00 * sqrt(4 pi).
expect_integral k_sh.exr "$(awk -v p=$PI4 -v OFMT=%.15g 'BEGIN { v = sqrt(p); print v, v, v }')" 1e-4

step "every layout"
for L in latlong vstrip hstrip hcross vcross sphere angular octahedral paraboloid; do
    expect_ok "$IBL" synth constant c_$L.exr --to $L --size 64 --value 0.5,1,2
    expect_integral c_$L.exr "$(awk -v p=$PI4 -v OFMT=%.15g 'BEGIN { print 0.5 * p, p, 2 * p }')" 1e-5
done
expect_ok "$IBL" synth constant "c_faces_%s.exr" --to faces --size 32
for face in px nx py ny pz nz; do expect_file c_faces_$face.exr; done
ok "six faces"

step "SH from a JSON file (CONVENTIONS.md format)"
cat >sh.json <<'JSON'
{"order": 1, "basis": "real-orthonormal-yup-v1", "coefficients": [[1, 2, 3], [0, 0, 0], [0.1, 0.2, 0.3], [0, 0, 0]]}
JSON
expect_ok "$IBL" synth sh sh_json.exr --sh sh.json --size 128
expect_integral sh_json.exr "$(awk -v p=$PI4 -v OFMT=%.15g 'BEGIN { s = sqrt(p); print s, 2 * s, 3 * s }')" 1e-4
echo '{"basis": "other", "coefficients": [1]}' >other.json
expect_error 1 other.json "$IBL" synth sh bad.exr --sh other.json
expect_error 2 "--sh" "$IBL" synth sh bad.exr --sh 1,2
expect_error 2 "--sh" "$IBL" synth sh bad.exr

step "options a kind does not use are refused"
expect_error 2 "--gradient" "$IBL" synth constant bad.exr --gradient 1
expect_error 2 "--half-angle" "$IBL" synth checker bad.exr --half-angle 5
expect_error 2 "--value" "$IBL" synth axes bad.exr --value 1
expect_error 2 "--direction" "$IBL" synth linear bad.exr --direction 0,0,0
expect_error 2 "--value" "$IBL" synth constant bad.exr --value 1,2

step "chrome: deterministic for a seed, different across seeds, gradient integral 2 pi (sky + ground)"
expect_ok "$IBL" synth chrome ch1.exr --size 64 --seed 7 --count 4
expect_ok "$IBL" synth chrome ch1b.exr --size 64 --seed 7 --count 4
expect_ok "$IBL" synth chrome ch2.exr --size 64 --seed 8 --count 4
expect_similar ch1.exr ch1b.exr 0
( expect_similar ch1.exr ch2.exr 1e-3 ) >/dev/null 2>&1 && die "seeds 7 and 8 gave the same chrome map"
ok "seed 7 != seed 8"
expect_ok "$IBL" synth chrome ch0.exr --size 64 --count 0 --sky 0.3 --ground 0.1
expect_integral ch0.exr "$(awk -v p=$PI -v OFMT=%.15g 'BEGIN { v = 2 * p * 0.4; print v, v, v }')" 1e-4
expect_error 2 "--seed" "$IBL" synth constant bad.exr --seed 3
expect_error 2 "--count" "$IBL" synth chrome bad.exr --count 5000

step "output formats"
expect_ok "$IBL" synth constant f.hdr --size 64 --value 0.5
expect_ok "$IBL" synth constant f.png --size 64 --value 0.5
expect_ok "$IBL" synth constant f_half.exr --size 64 --value 0.5 --format exr-half
j=$(info_json f_half.exr)
[ "$(json_number "$j" bitsPerChannel)" = 16 ] || die "--format exr-half did not write half"
ok "exr-half is 16-bit"

finish
