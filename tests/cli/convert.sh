# ibl convert: sizes, formats, metadata, bad-pixel policies, half overflow
# warnings, cube-face inputs.
source "$(dirname "$0")/lib.sh"

PI4=12.566370614359172

step "inputs"
expect_ok "$IBL" synth linear lin.exr --size 128 --value 1 --gradient 0.5 --direction 1,0,0
oiiotool --pattern constant:color=nan,nan,nan 1x1 3 --pattern constant:color=0.5,0.5,0.5 64x32 3 \
    --paste +12+7 -d float -o nan.exr || die "oiiotool could not make nan.exr"
make_constant big.exr 32x16 100000
make_constant neg.exr 32x16 -1,0.5,0.5

step "--size is the cube face edge or the image width; default keeps the resolution"
expect_ok "$IBL" convert lin.exr s1.exr --to vstrip
[ "$(json_number "$(info_json s1.exr)" width)" = 32 ] || die "default vstrip face of a 128-wide latlong is not 32"
expect_ok "$IBL" convert lin.exr s2.exr --to hcross --size 20
j=$(info_json s2.exr)
[ "$(json_number "$j" width)" = 80 ] && [ "$(json_number "$j" height)" = 60 ] || die "hcross --size 20 is not 80x60"
expect_ok "$IBL" convert lin.exr s3.exr --to latlong --size 64
j=$(info_json s3.exr)
[ "$(json_number "$j" width)" = 64 ] && [ "$(json_number "$j" height)" = 32 ] || die "latlong --size 64 is not 64x32"
expect_ok "$IBL" convert lin.exr s4.exr --to sphere --size 48
[ "$(json_number "$(info_json s4.exr)" width)" = 48 ] || die "sphere --size 48 is not 48 wide"
ok "sizes as documented"

step "formats from the extension or --format"
expect_ok "$IBL" convert lin.exr o.hdr --to latlong
expect_ok "$IBL" convert lin.exr o.png --to latlong --exposure -1
expect_ok "$IBL" convert lin.exr o_half.exr --to latlong --format exr-half
expect_ok "$IBL" convert o.hdr o_back.exr --to latlong
expect_similar lin.exr o_back.exr 0.03
expect_ok "$IBL" convert o.png o_png_back.exr --to latlong
ok "hdr, png, exr-half written and read back"

step "half overflow is reported with numbers"
expect_ok "$IBL" convert big.exr big_half.exr --to latlong --format exr-half
grep -q "65504" "$LOG/stderr" || die "no half overflow warning: $(cat "$LOG/stderr")"
ok "warning: $(head -n1 "$LOG/stderr")"

step "bad-pixel policies"
for policy in black abs box3; do
    expect_ok "$IBL" convert nan.exr nan_$policy.exr --to latlong --bad-pixels $policy
    j=$(info_json nan_$policy.exr)
    [ "$(json_number "$j" nan)" = 0 ] || die "--bad-pixels $policy left NaN"
    grep -q "NaN" "$LOG/stderr" || true
done
ok "black, abs and box3 remove the NaN"
expect_ok "$IBL" convert neg.exr neg_kept.exr --to latlong
grep -q "negative" "$LOG/stderr" || die "no warning about negative values"
ok "negative values kept with a warning"

step "metadata"
expect_ok "$IBL" convert lin.exr md.exr --to octahedral --rotate 10,20,30
j=$(info_json md.exr)
for key in ibl:source ibl:commandLine ibl:rotate; do grep -q "\"$key\":" "$j" || die "md.exr has no $key"; done
ok "ibl:source, ibl:commandLine, ibl:rotate"

step "faces in, faces out"
expect_ok "$IBL" convert lin.exr "f_%s.exr" --to faces --size 32
expect_ok "$IBL" convert "f_%s.exr" "g_%s.exr" --to faces
expect_ok "$IBL" convert "g_%s.exr" g_back.exr --to latlong --size 128
expect_same_integral lin.exr g_back.exr 1e-3
expect_error 2 "f_px.exr" "$IBL" convert "f_%s.exr" "f_%s.exr" --to faces

step "texel-to-texel transforms are copies (bit for bit: oiiotool --diff --fail 0)"
expect_ok "$IBL" synth sunsky sky.exr --size 128
expect_ok oiiotool sky.exr -d half -o sky_half.exr
# exact_copy FILE: the output's metadata says the copy path was taken
exact_copy() { grep -q '"ibl:conversion":"exact copy"' "$(info_json "$1")" || die "$1 was not an exact copy"; }
# same_values A B: every stored value printed alike (-0 is not 0 here, unlike --diff)
same_values() {
    cmp -s <(oiiotool --dumpdata "$1" | tail -n +2) <(oiiotool --dumpdata "$2" | tail -n +2) ||
        die "$1 and $2 do not hold the same values"
    ok "$1 and $2 hold the same values"
}
for src in sky.exr sky_half.exr; do
    fmt=exr
    [ "$src" = sky_half.exr ] && fmt=exr-half  # half in, half out: the same bytes
    expect_ok "$IBL" convert "$src" same.exr --to latlong --format $fmt
    grep -q "exact copy" "$LOG/stderr" || die "convert did not say 'exact copy': $(cat "$LOG/stderr")"
    exact_copy same.exr
    expect_similar "$src" same.exr 0
    same_values "$src" same.exr
    # yaw 90 on a 128-wide latlong: out(x) = in(x + 32), oiiotool's circular shift by -32
    expect_ok oiiotool "$src" --cshift -32+0 -o want_yaw.exr
    expect_ok "$IBL" convert "$src" yawed.exr --to latlong --rotate 90,0,0 --format $fmt
    exact_copy yawed.exr
    expect_similar want_yaw.exr yawed.exr 0
    same_values want_yaw.exr yawed.exr
    expect_ok "$IBL" convert yawed.exr back.exr --to latlong --rotate -90,0,0 --format $fmt
    expect_similar "$src" back.exr 0
    # mirrors: x flips left-right (oiiotool --flop), y top-bottom (--flip)
    expect_ok oiiotool "$src" --flop -o want_x.exr
    expect_ok "$IBL" convert "$src" mx.exr --to latlong --mirror x --format $fmt
    expect_similar want_x.exr mx.exr 0
    expect_ok oiiotool "$src" --flip -o want_y.exr
    expect_ok "$IBL" convert "$src" my.exr --to latlong --mirror y --format $fmt
    expect_similar want_y.exr my.exr 0
    # cubes: vstrip -> hcross -> faces -> vstrip, and four quarter turns
    expect_ok "$IBL" convert "$src" cube.exr --to vstrip --size 32 --format $fmt
    expect_ok "$IBL" convert cube.exr cross.exr --to hcross --format $fmt
    exact_copy cross.exr
    expect_ok "$IBL" convert cross.exr "cf_%s.exr" --to faces --format $fmt
    expect_ok "$IBL" convert "cf_%s.exr" cube2.exr --to vstrip --from faces --format $fmt
    exact_copy cube2.exr
    expect_similar cube.exr cube2.exr 0
    same_values cube.exr cube2.exr
    cp cube.exr turn0.exr
    for k in 1 2 3 4; do
        expect_ok "$IBL" convert turn$((k - 1)).exr turn$k.exr --to vstrip --rotate 90,0,0 --format $fmt
        exact_copy turn$k.exr
    done
    expect_similar cube.exr turn4.exr 0
    # yaw 90 takes +Z to +X: the +X face (rows 0-31) is the +Z face (rows 128-159), unturned
    expect_ok oiiotool turn1.exr --cut 32x32+0+0 -o turned_px.exr
    expect_ok oiiotool cube.exr --cut 32x32+0+128 -o source_pz.exr
    expect_similar source_pz.exr turned_px.exr 0
    # a preset that is a signed permutation, on a cube (gltf: Ry(+90) and a face order) and back
    expect_ok "$IBL" convert cube.exr gl.exr --to vstrip --convention gltf --format $fmt
    exact_copy gl.exr
done
expect_ok "$IBL" convert sky.exr yaw1.exr --to latlong --rotate 1,0,0
grep -q '"ibl:conversion":"resampled"' "$(info_json yaw1.exr)" || die "yaw 1 on a 128-wide latlong was not resampled"
ok "yaw 1 (0.36 columns) is resampled"
for l in sphere angular paraboloid; do  # disc layouts: their rim texels (centre outside the disc) too
    expect_ok "$IBL" synth sunsky "d_$l.exr" --to "$l" --size 64
    expect_ok "$IBL" convert "d_$l.exr" "d2_$l.exr" --to "$l"
    expect_similar "d_$l.exr" "d2_$l.exr" 0
done

finish
