# --to-convention: outputs laid out for another tool (docs/conventions.md,
# "Writing for a tool"). The round-trip table: every preset x latlong and
# every cube arrangement x float and half, written with --to-convention X and
# read back with --convention X, bit for bit (oiiotool --diff --fail 0); and
# per preset a landmark from docs/conventions.md, found in the written file
# by `ibl info` (which reads it as ours): a cap at our direction w lands at
# the file direction the documentation says the tool shows w at.
source "$(dirname "$0")/lib.sh"

PRESETS="openexr mitsuba oiio-zup blender gltf three pbrt-v3 unity unreal gl-cube dx-cube"
FACES="px nx py ny pz nz"

step "--help lists every preset, on convert, filter and synth"
for sub in convert filter synth; do
    expect_ok "$IBL" $sub --help
    for p in $PRESETS; do grep -q -- "$p" "$LOG/stdout" || die "ibl $sub --help does not list $p"; done
done
ok "every preset listed for --to-convention"

step "inputs: uniform noise (no symmetry for a wrong map to hide behind), float and half"
oiiotool --pattern noise:type=uniform:min=0:max=4:seed=3 64x32 3 -d float -o base_float_latlong.exr ||
    die "oiiotool could not make the noise probe"
oiiotool base_float_latlong.exr -d half -o base_half_latlong.exr || die "oiiotool could not make the half probe"
for t in float half; do
    fmt=exr
    [ $t = half ] && fmt=exr-half
    for l in vstrip hstrip hcross vcross; do
        expect_ok "$IBL" convert base_${t}_latlong.exr base_${t}_$l.exr --to $l --size 8 --format $fmt -q
    done
    expect_ok "$IBL" convert base_${t}_latlong.exr "base_${t}_faces_%s.exr" --to faces --size 8 --format $fmt -q
done

# files LAYOUT STEM: the file names of a probe (six for faces)
files() {
    if [ "$1" = faces ]; then
        for f in $FACES; do echo "$2_$f.exr"; done
    else
        echo "$2.exr"
    fi
}
name() { [ "$1" = faces ] && echo "$2_%s.exr" || echo "$2.exr"; }

# diffs PAIRS...: one oiiotool run over "A:B" pairs (--diff --fail 0 each);
# prints PASS or FAILURE per pair, in order.
diffs() {
    local args=()
    for pr in "$@"; do args+=("${pr%%:*}" "${pr#*:}" --diff --pop --pop); done
    oiiotool --fail 0 "${args[@]}" 2>&1 | grep -E '^(PASS|FAILURE|WARNING)$' >"$LOG/diffs"
    [ "$(wc -l <"$LOG/diffs")" -eq $# ] || die "oiiotool compared $(wc -l <"$LOG/diffs") of $# pairs"
    cat "$LOG/diffs"
}

step "round trip: --to-convention X, then --convention X, bit for bit"
rows=0
for p in $PRESETS; do
    back_pairs=() out_pairs=() groups=()
    for l in latlong vstrip hstrip hcross vcross faces; do
        if [ $l = latlong ] && { [ $p = gl-cube ] || [ $p = dx-cube ]; }; then continue; fi
        for t in float half; do
            fmt=exr
            [ $t = half ] && fmt=exr-half
            base=base_${t}_$l
            [ $l = faces ] && base=base_${t}_faces
            out=to_${p}_${t}_$l
            back=back_${p}_${t}_$l
            run "$IBL" convert "$(name $l $base)" "$(name $l $out)" --to $l --to-convention $p --format $fmt
            [ $RC -eq 0 ] || die "exit $RC: convert --to-convention $p ($l, $t)"
            grep -q "an exact copy" "$LOG/stderr" || die "--to-convention $p on $l ($t) is not an exact copy"
            run "$IBL" convert "$(name $l $out)" "$(name $l $back)" --to $l --convention $p --format $fmt
            [ $RC -eq 0 ] || die "exit $RC: convert --convention $p ($l, $t)"
            grep -q "an exact copy" "$LOG/stderr" || die "--convention $p on $l ($t) is not an exact copy"
            a=($(files $l $base)) b=($(files $l $back)) o=($(files $l $out))
            for k in "${!a[@]}"; do
                back_pairs+=("${a[$k]}:${b[$k]}")
                out_pairs+=("${a[$k]}:${o[$k]}")
                groups+=("$l-$t")
            done
            rows=$((rows + 1))
        done
    done
    # every file read back equals its source, bit for bit
    k=0
    for r in $(diffs "${back_pairs[@]}"); do
        [ "$r" = PASS ] || die "$p: ${back_pairs[$k]#*:} differs from ${back_pairs[$k]%%:*}"
        k=$((k + 1))
    done
    # the written files: ours (openexr, mitsuba) unchanged; every other preset moves
    # texels in each probe (some face may stay, e.g. gl-cube's +Z)
    results=($(diffs "${out_pairs[@]}"))
    for g in $(printf '%s\n' "${groups[@]}" | sort -u); do
        moved=0
        for k in "${!groups[@]}"; do [ "${groups[$k]}" = "$g" ] && [ "${results[$k]}" != PASS ] && moved=1; done
        if [ $p = openexr ] || [ $p = mitsuba ]; then
            [ $moved = 0 ] || die "--to-convention $p changed the $g probe (it is our own convention)"
        else
            [ $moved = 1 ] || die "--to-convention $p left the $g probe unchanged"
        fi
    done
done
ok "$rows round trips (11 presets x 6 layouts x float, half, less gl-cube and dx-cube on latlong) bit for bit"

step "metadata: ibl:toConvention, and no OpenEXR envmap attribute unless the preset is ours"
oiiotool --info -v to_gltf_float_vstrip.exr | grep -q 'ibl:toConvention: "gltf"' || die "no ibl:toConvention = gltf"
# OpenImageIO shows the EXR envmap attribute as textureformat "CubeFace Environment"
oiiotool --info -v to_gltf_float_vstrip.exr | grep -q 'Environment' && die "a gltf vstrip claims the OpenEXR envmap convention"
oiiotool --info -v to_openexr_float_vstrip.exr | grep -q 'CubeFace Environment' || die "an openexr vstrip lost its envmap attribute"
ok "ibl:toConvention written, envmap only for ours"

# landmark PRESET LAYOUT "x,y,z" (cap at our direction) "x y z" (where the file
# holds it, read as ours): the brightest direction `ibl info` reports.
landmark() {
    local p=$1 l=$2 cap=$3 want=$4
    expect_ok "$IBL" synth cap lm_${p}_$l.exr --to $l --size 32 --direction "$cap" --half-angle 8 --radiance 10 \
        --sky 0.1 --to-convention $p
    local got
    got=$(json_array "$(info_json lm_${p}_$l.exr)" direction)
    read -r g0 g1 g2 <<<"$got"
    read -r w0 w1 w2 <<<"$want"
    # within a degree: the cap is symmetric about the file direction, so its centroid is on it
    awk -v a="$g0" -v b="$g1" -v c="$g2" -v x="$w0" -v y="$w1" -v z="$w2" \
        'BEGIN { exit !(a * x + b * y + c * z > cos(3.14159265 / 180)) }' ||
        die "--to-convention $p ($l): the cap at our ($cap) is at file ($got), expected ($want)"
    ok "$p $l: our ($cap) is held at file direction ($want)"
}

step "a file written for a tool and read otherwise says how to read it back"
expect_ok "$IBL" convert to_gltf_float_vstrip.exr x_ours.exr --to vstrip
grep -q "was written for gltf (ibl:toConvention) but is read as ours; .*--convention gltf" "$LOG/stderr" ||
    die "no warning reading a gltf file as ours"
expect_ok "$IBL" filter to_unity_float_vstrip.exr x_f.exr --kernel ggx --size 4 -q
grep -q "was written for unity" "$LOG/stderr" || die "filter: no warning reading a unity file as ours"
expect_ok "$IBL" convert to_gltf_float_vstrip.exr x_unity.exr --to vstrip --convention unity
grep -q "is read with --convention unity" "$LOG/stderr" || die "no warning reading a gltf file as unity"
expect_ok "$IBL" convert to_gltf_float_vstrip.exr x_gltf.exr --to vstrip --convention gltf
grep -q "was written for" "$LOG/stderr" && die "a warning reading a gltf file with --convention gltf"
expect_ok "$IBL" convert to_mitsuba_float_vstrip.exr x_m.exr --to vstrip
grep -q "was written for" "$LOG/stderr" && die "a warning reading a mitsuba (our own) file as ours"
ok "warned when read as another convention, quiet when read with its own or when it is ours"

step "landmarks from docs/conventions.md (latlongs: file +Z is the image centre, +X is u = 0.25)"
landmark openexr latlong 1,0,0 "1 0 0"   # OIIO's +X is at s = 0.25, as ours
landmark mitsuba latlong 1,0,0 "1 0 0"   # a sun at Mitsuba +X is at u = 0.25
landmark oiio-zup latlong 1,0,0 "0 0 1"  # OIIO's centre (s = 0.5) is our +X
landmark oiio-zup latlong 0,0,-1 "-1 0 0"  # s = 0.75 is OIIO +Y = our -Z
landmark blender latlong 1,0,0 "0 0 1"   # Blender's sun at +X is at the image centre
landmark gltf latlong 1,0,0 "0 0 1"      # three.js equirectUv: centre +X
landmark gltf latlong 0,0,1 "-1 0 0"     # u = 0.75: +Z
landmark pbrt-v3 latlong 1,0,0 "0 0 -1"  # u = 0 (left edge) is our +X
landmark pbrt-v3 latlong -1,0,0 "0 0 1"  # the image centre is our -X
landmark unity latlong -1,0,0 "0 0 1"    # the centre looks along Unity +X = our -X
landmark unity latlong 0,0,1 "1 0 0"     # Unity forward (u = 0.25) is our +Z
landmark unreal latlong 0,0,-1 "0 0 1"   # the centre is UE -Y = our -Z
landmark unreal latlong 1,0,0 "-1 0 0"   # UE forward +X (u = 0.75) is our +X

step "landmarks: cube slots (read as ours, slot 0 is +X, slot 2 +Y, slot 4 +Z)"
landmark gl-cube vstrip -1,0,0 "1 0 0"   # GL's +X face centre holds our -X
landmark dx-cube vstrip 0,0,1 "0 0 1"    # pz (front) is our +Z
landmark gltf vstrip -1,0,0 "1 0 0"      # three.js' px centre shows our -X
landmark three vstrip -1,0,0 "1 0 0"
landmark three latlong 1,0,0 "0 0 1"
landmark unity vstrip -1,0,0 "1 0 0"     # Unity's +X slot is Unity +X = our -X
landmark unity hcross 0,0,1 "0 0 1"      # Unity's +Z (front) slot is our +Z
landmark unreal vstrip 0,1,0 "0 0 1"     # UE's +Z slot (up) is our +Y

step "usage errors"
expect_error 2 "unknown convention" "$IBL" convert base_float_latlong.exr x.exr --to latlong --to-convention unty
expect_error 2 "cube layouts only" "$IBL" convert base_float_latlong.exr x.exr --to latlong --to-convention gl-cube
expect_error 2 "container's own face order" "$IBL" convert base_float_latlong.exr x.ktx2 --to-convention unity
expect_error 2 "cube layouts only" "$IBL" synth cap x.exr --to-convention dx-cube
expect_error 2 "cube layouts only" "$IBL" filter base_float_latlong.exr x.exr --kernel ggx --to latlong \
    --to-convention gl-cube

step "filter and synth write the same layout as convert"
expect_ok "$IBL" filter base_float_vstrip.exr f_ours.exr --kernel ggx --roughness 0.5 --size 8 -q
expect_ok "$IBL" filter base_float_vstrip.exr f_unity.exr --kernel ggx --roughness 0.5 --size 8 --to-convention unity -q
expect_ok "$IBL" convert f_ours.exr f_ours_unity.exr --to vstrip --to-convention unity -q
oiiotool f_ours_unity.exr f_unity.exr --fail 0 --diff >"$LOG/stdout" 2>&1 || die "filter --to-convention unity differs from convert"
ok "filter --to-convention unity = filter, then convert --to-convention unity"
expect_ok "$IBL" filter base_float_vstrip.exr "fm_%d.exr" --kernel ggx --mips 3 --size 8 --to-convention gltf -q
expect_ok "$IBL" convert fm_0.exr fm_0_back.exr --to vstrip --convention gltf -q
expect_ok "$IBL" filter base_float_vstrip.exr "fo_%d.exr" --kernel ggx --mips 3 --size 8 -q
oiiotool fo_0.exr fm_0_back.exr --fail 0 --diff >"$LOG/stdout" 2>&1 || die "filter --mips --to-convention gltf level 0 does not read back"
ok "a mip chain written for gltf reads back level for level"
expect_ok "$IBL" synth axes ax.exr --to hcross --size 8
expect_ok "$IBL" synth axes ax_unreal.exr --to hcross --size 8 --to-convention unreal
expect_ok "$IBL" convert ax_unreal.exr ax_back.exr --to hcross --convention unreal
oiiotool ax.exr ax_back.exr --fail 0 --diff >"$LOG/stdout" 2>&1 || die "synth --to-convention unreal does not read back"
ok "synth --to-convention unreal reads back bit for bit"

step "a latlong whose width is not a multiple of 4 is resampled for a quarter yaw, with a warning"
expect_ok "$IBL" synth cap odd_gltf.exr --size 30 --to-convention gltf
grep -q "resampled" "$LOG/stderr" || die "no warning that --to-convention gltf resampled a 30-wide latlong"
ok "warning: $(head -n1 "$LOG/stderr")"

finish
