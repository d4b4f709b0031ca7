# Identity chains: latlong -> every layout -> latlong keeps the probe (exact
# for a constant, close for a smooth probe), energy is conserved, and
# rotations by 360 degrees are the identity.
source "$(dirname "$0")/lib.sh"

PI4=12.566370614359172
LAYOUTS=${IBL_TEST_LAYOUTS:-"vstrip hstrip hcross vcross faces sphere angular octahedral paraboloid"}

# Per-pixel tolerance of the smooth probe (values 0.3..1.7) after the chain,
# as expect_similar arguments. Cube layouts sample at the latlong equator's
# rate; octahedral is equal-area. The mirror ball squeezes the hemisphere
# around +Z into its outer rim (one rim texel spans ~30 degrees), and the
# paraboloid's two discs meet at the z = 0 circle, so a few texels there
# may differ more (a budget of 1% resp. 0.5% of the pixels, and a hard limit).
tolerance() {
    case $1 in
        sphere) echo 0.01 1 0.2 ;;
        paraboloid) echo 0.01 0.5 0.05 ;;
        angular | octahedral) echo 0.01 ;;
        *) echo 0.003 ;;
    esac
}

# out_name LAYOUT BASE -> file name (a %s pattern for faces).
out_name() { [ "$1" = faces ] && echo "$2_%s.exr" || echo "$2.exr"; }

step "test probes (ibl synth)"
expect_ok "$IBL" synth constant const.exr --size 128 --value 0.25,0.5,2
expect_ok "$IBL" synth linear lin.exr --size 256 --value 1 --gradient 0.5,0.3,0.7 --direction 1,0.5,0.3
expect_integral const.exr "$(awk -v p=$PI4 -v OFMT=%.15g 'BEGIN { print 0.25 * p, 0.5 * p, 2 * p }')" 1e-5

step "constant: latlong -> LAYOUT -> latlong is exact"
for L in $LAYOUTS; do
    f=$(out_name "$L" c_"$L")
    expect_ok "$IBL" convert const.exr "$f" --to "$L"
    expect_same_integral const.exr "$f" 1e-5
    expect_ok "$IBL" convert "$f" c_"$L"_back.exr --to latlong --size 128 --from "$L"
    expect_similar const.exr c_"$L"_back.exr 1e-5
done
for face in px nx py ny pz nz; do expect_file c_faces_"$face".exr; done
ok "six face files written"

step "smooth probe: latlong -> LAYOUT -> latlong is close and conserves energy"
for L in $LAYOUTS; do
    f=$(out_name "$L" l_"$L")
    expect_ok "$IBL" convert lin.exr "$f" --to "$L"
    expect_same_integral lin.exr "$f" 1e-3
    expect_ok "$IBL" convert "$f" l_"$L"_back.exr --to latlong --size 256
    expect_same_integral lin.exr l_"$L"_back.exr 1e-3
    expect_similar lin.exr l_"$L"_back.exr $(tolerance "$L")
done

step "layout is detected from the file's attributes (square octahedral, 2:1 paraboloid)"
j=$(info_json l_octahedral.exr)
grep -q '"layout":"octahedral"' "$j" || die "l_octahedral.exr not detected as octahedral: $(head -c 300 "$j")"
ok "l_octahedral.exr detected as octahedral"
j=$(info_json l_paraboloid.exr)
grep -q '"layout":"paraboloid"' "$j" || die "l_paraboloid.exr not detected as paraboloid"
ok "l_paraboloid.exr detected as paraboloid"

step "rotations by 360 degrees are the identity"
expect_ok "$IBL" convert lin.exr r0.exr --to latlong
for rot in 360,0,0 0,360,0 0,0,360 -360,360,720; do
    expect_ok "$IBL" convert lin.exr r_"$rot".exr --to latlong --rotate "$rot"
    expect_similar r0.exr r_"$rot".exr 1e-4
done
expect_similar lin.exr r0.exr 0.005

step "yaw 90 shifts a latlong left by a quarter of its width"
expect_ok "$IBL" convert lin.exr yaw90.exr --to latlong --rotate 90,0,0
oiiotool lin.exr --cshift -64+0 -o shifted.exr || die "oiiotool --cshift failed"
expect_similar shifted.exr yaw90.exr 0.005

step "mirror twice is the identity; mirror y flips a latlong upside down"
expect_ok "$IBL" convert lin.exr my.exr --to latlong --mirror y
oiiotool lin.exr --flip -o flipped.exr || die "oiiotool --flip failed"
expect_similar flipped.exr my.exr 0.005
expect_ok "$IBL" convert my.exr myy.exr --to latlong --mirror y
expect_similar r0.exr myy.exr 0.005

finish
