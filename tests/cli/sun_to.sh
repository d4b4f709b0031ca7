# convert --sun-to DIR [--sun-from DIR]: the brightest region (as `ibl info`
# reports it) moved to DIR by the rotation of smallest angle, after
# --convention, --mirror and --rotate. The oracle is `ibl info` on the
# output: its brightest direction within one output texel of DIR.
source "$(dirname "$0")/lib.sh"

# expect_brightest FILE "x y z" DEGREES: ibl info's brightest direction within DEGREES of (x, y, z)
expect_brightest() {
    local got
    got=$(json_array "$(info_json "$1")" direction)
    read -r g0 g1 g2 <<<"$got"
    read -r w0 w1 w2 <<<"$2"
    awk -v a="$g0" -v b="$g1" -v c="$g2" -v x="$w0" -v y="$w1" -v z="$w2" -v t="$3" 'BEGIN {
        n = sqrt(x * x + y * y + z * z); d = (a * x + b * y + c * z) / n; if (d > 1) d = 1;
        exit !(atan2(sqrt(1 - d * d), d) * 180 / 3.14159265358979 <= t) }' ||
        die "brightest direction of $1 is ($got), expected ($2) within $3 degrees"
    ok "brightest of $(basename "$1") ($got) within $3 deg of ($2)"
}

# one texel of the 256 x 128 latlong outputs: 180 / 128 degrees
TEXEL=1.41

step "inputs: a small bright cap off every axis, a sun-sky probe"
expect_ok "$IBL" synth cap cap.exr --size 256 --direction 1,2,3 --half-angle 3 --radiance 50 --sky 0.2
expect_brightest cap.exr "1 2 3" $TEXEL
expect_ok "$IBL" synth sunsky sky.exr --size 256 --direction -2,1,0.5
expect_ok "$IBL" convert cap.exr cap_vstrip.exr --to vstrip --size 64 -q

step "--sun-to x,y,z and azimuth,elevation"
expect_ok "$IBL" convert cap.exr up.exr --to latlong --sun-to 0,1,0
grep -q "brightest region" "$LOG/stderr" || die "no note of the rotation"
expect_brightest up.exr "0 1 0" $TEXEL
expect_ok "$IBL" convert cap.exr azel.exr --to latlong --sun-to 90,30   # (sin 90 cos 30, sin 30, cos 90 cos 30)
expect_brightest azel.exr "0.8660254 0.5 0" $TEXEL
expect_ok "$IBL" convert sky.exr sky_front.exr --to latlong --sun-to 0,0.2,1
expect_brightest sky_front.exr "0 0.2 1" $TEXEL
j=$(info_json up.exr)
grep -q '"ibl:sunTo":"0,1,0"' "$j" || die "no ibl:sunTo in the metadata"
ok "ibl:sunTo in the metadata"

step "after --rotate, --mirror, --convention, and from a cube"
expect_ok "$IBL" convert cap.exr rot.exr --to latlong --rotate 45,10,-20 --mirror x --sun-to -1,0,0
expect_brightest rot.exr "-1 0 0" $TEXEL
expect_ok "$IBL" convert cap_vstrip.exr conv.exr --to latlong --size 256 --convention unity --sun-to 0,-1,1
expect_brightest conv.exr "0 -1 1" $TEXEL
expect_ok "$IBL" convert cap.exr cube_out.exr --to hcross --size 64 --sun-to 0,0,-1
expect_brightest cube_out.exr "0 0 -1" 1.8   # one texel at the face centre: 2 atan(1/64)

step "--sun-from: a given direction; +Z to +X is the yaw of 90 degrees, an exact copy"
expect_ok "$IBL" convert cap.exr yaw.exr --to latlong --rotate 90,0,0
expect_ok "$IBL" convert cap.exr sunyaw.exr --to latlong --sun-from 0,0,1 --sun-to 1,0,0
grep -q "an exact copy" "$LOG/stderr" || die "--sun-from 0,0,1 --sun-to 1,0,0 is not an exact copy"
oiiotool yaw.exr sunyaw.exr --fail 0 --diff >"$LOG/stdout" 2>&1 || die "--sun-from +Z --sun-to +X differs from --rotate 90,0,0"
ok "the same file as --rotate 90,0,0"
expect_ok "$IBL" convert cap.exr same.exr --to latlong --sun-to 1,2,3
expect_brightest same.exr "1 2 3" $TEXEL

step "filter --sun-to: the input turned before filtering"
expect_ok "$IBL" filter sky.exr f_up.exr --kernel ggx --roughness 0.2 --to latlong --size 128 --sun-to 0,1,0
expect_brightest f_up.exr "0 1 0" 2.82   # one texel of the 128 x 64 output
j=$(info_json f_up.exr)
grep -q '"ibl:sunTo":"0,1,0"' "$j" || die "filter: no ibl:sunTo in the metadata"
expect_ok "$IBL" filter sky.exr "fm_%d.exr" --kernel ggx --mips 2 --to vstrip --size 32 --sun-to 0,0,1 -q
expect_brightest fm_0.exr "0 0 1" 3.6   # one texel at the face centre: 2 atan(1/32)
expect_error 2 "--sun-from needs --sun-to" "$IBL" filter sky.exr x.exr --kernel ggx --sun-from 0,1,0

step "usage errors"
expect_error 2 "--sun-from needs --sun-to" "$IBL" convert cap.exr x.exr --to latlong --sun-from 0,1,0
expect_error 2 "a zero vector has no direction" "$IBL" convert cap.exr x.exr --to latlong --sun-to 0,0,0
expect_error 2 "expected x,y,z or azimuth,elevation" "$IBL" convert cap.exr x.exr --to latlong --sun-to 1
expect_error 2 "is not a number" "$IBL" convert cap.exr x.exr --to latlong --sun-to up

finish
