# Bad inputs and bad usage: each gives one line naming the file, exit 1 (bad
# input) or 2 (usage), no crash, no hang, and leaves the folder as it was
# (no output, no temp file, existing files untouched).
source "$(dirname "$0")/lib.sh"

step "inputs (made with oiiotool)"
make_constant good.exr 64x32 0.25,0.5,1
make_constant square.exr 32x32 1
make_constant odd.exr 3x7 1
: >empty.exr
echo "this is not an image" >text.exr
head -c 300 good.exr >truncated.exr
oiiotool --pattern constant:color=nan,nan,nan 1x1 3 --pattern constant:color=0.5,0.5,0.5 64x32 3 \
    --paste +12+7 -d float -o nan.exr || die "oiiotool could not make nan.exr"
make_constant existing.exr 16x8 0.75
ok "inputs made"
inputs_sum=$(sha256sum good.exr nan.exr square.exr existing.exr)

step "unreadable inputs (exit 1)"
expect_error 1 missing.exr "$IBL" convert missing.exr out.exr --to vstrip
expect_error 1 empty.exr "$IBL" convert empty.exr out.exr --to vstrip
expect_error 1 text.exr "$IBL" convert text.exr out.exr --to vstrip
expect_error 1 truncated.exr "$IBL" convert truncated.exr out.exr --to vstrip
expect_error 1 missing.exr "$IBL" info missing.exr
expect_error 1 text.exr "$IBL" info text.exr
expect_error 1 truncated.exr "$IBL" info truncated.exr --json

step "layout cannot be decided or does not fit (exit 1)"
expect_error 1 "odd.exr: cannot tell the layout of a 3x7 image" "$IBL" convert odd.exr out.exr --to latlong
expect_error 1 "odd.exr: cannot tell the layout of a 3x7 image" "$IBL" info odd.exr
expect_error 1 "square.exr" "$IBL" convert square.exr out.exr --to latlong
grep -q -- "--from" "$LOG/stderr" || die "the square-image message does not ask for --from"
expect_error 1 "odd.exr" "$IBL" convert odd.exr out.exr --from latlong --to vstrip
expect_error 1 "good.exr" "$IBL" convert good.exr out.exr --from vcross --to vstrip

step "NaN pixels are refused by default (exit 1), with the count and first pixel"
expect_error 1 "nan.exr: 3 NaN and 0 Inf values, first at pixel (12, 7)" "$IBL" convert nan.exr out.exr --to vstrip
grep -q -- "--bad-pixels" "$LOG/stderr" || die "the NaN message does not name --bad-pixels"

step "outputs that cannot be written (exit 1)"
expect_error 1 "no/such/folder/out.exr" "$IBL" convert good.exr no/such/folder/out.exr --to vstrip
expect_error 1 "no/such/folder/out.exr" "$IBL" synth constant no/such/folder/out.exr --size 16

step "the input is never the output"
expect_error 2 "good.exr" "$IBL" convert good.exr good.exr --to latlong
expect_error 2 "good.exr" "$IBL" convert good.exr ./good.exr --to latlong

step "bad sizes (exit 2)"
for size in 0 -5 4e9 4000000000 abc 1.5; do
    expect_error 2 "--size" "$IBL" convert good.exr out.exr --to vstrip --size "$size"
    expect_error 2 "--size" "$IBL" synth constant out.exr --size "$size"
done
expect_error 2 "--size" "$IBL" convert good.exr out.exr --to latlong --size 33

step "unknown names (exit 2)"
expect_error 2 "nosuchlayout" "$IBL" convert good.exr out.exr --to nosuchlayout
expect_error 2 "nosuchlayout" "$IBL" convert good.exr out.exr --from nosuchlayout --to vstrip
expect_error 2 "nosuchlayout" "$IBL" info good.exr --from nosuchlayout
expect_error 2 "--convention" "$IBL" convert good.exr out.exr --to vstrip --convention nosuchconvention
expect_error 2 "tiff" "$IBL" convert good.exr out.exr --to vstrip --format tiff
expect_error 2 "out.tif" "$IBL" convert good.exr out.tif --to vstrip
expect_error 2 "policy" "$IBL" convert good.exr out.exr --to vstrip --bad-pixels maybe
expect_error 2 "nosuchkind" "$IBL" synth nosuchkind out.exr
expect_error 2 "--rotate" "$IBL" convert good.exr out.exr --to vstrip --rotate 1,2,x
expect_error 2 "--mirror" "$IBL" convert good.exr out.exr --to vstrip --mirror w

step "bad usage (exit 2)"
expect_error 2 "--to" "$IBL" convert good.exr out.exr
expect_error 2 "OUT" "$IBL" convert good.exr --to vstrip
expect_error 2 "--nosuchoption" "$IBL" convert good.exr out.exr --to vstrip --nosuchoption
expect_error 2 "nosuchcommand" "$IBL" nosuchcommand
expect_error 2 "subcommand" "$IBL"
expect_error 2 "--exposure" "$IBL" convert good.exr out.exr --to vstrip --exposure 1
expect_error 2 "--cells" "$IBL" synth constant out.exr --cells 8
expect_error 2 "%s" "$IBL" convert good.exr out.exr --to faces

step "options that never pass silently (exit 2, one line in the project's words)"
expect_error 2 "--roughness applies only to --brdf ggx" "$IBL" integrate good.exr --brdf lambert --roughness 0.3 --normal 0,1,0
expect_error 2 "--exponent applies only to --brdf phong" "$IBL" integrate good.exr --brdf ggx --exponent 8 --normal 0,1,0
expect_error 2 "--albedo applies only to --brdf lambert or phong" "$IBL" integrate good.exr --brdf ggx --albedo 0.5 --normal 0,1,0
expect_error 2 "--f0 applies only to --brdf ggx" "$IBL" integrate good.exr --f0 0.5 --normal 0,1,0
expect_error 2 "--colorspace ACEScg has no effect" "$IBL" convert good.exr out.exr --to vstrip --colorspace ACEScg
expect_ok "$IBL" convert good.exr out.png --to vstrip --colorspace sRGB --quiet
rm -f out.png
expect_error 2 "unknown option '--sizee' (did you mean --size?)" "$IBL" convert good.exr out.exr --to vstrip --sizee 3
expect_error 2 "unknown option '--frmes' (did you mean --frames?)" "$IBL" bench render --frmes 3
expect_error 2 "ibl bench render: unknown option '--nosuch'" "$IBL" bench render --out x --nosuch
expect_error 2 "--size: given 2 times" "$IBL" convert good.exr out.exr --to vstrip --size 8 --size 16
expect_error 2 "unexpected argument 'extra.exr'" "$IBL" convert good.exr out.exr extra.exr --to vstrip
expect_error 2 "--exposure applies only to PNG" "$IBL" filter good.exr out.exr --kernel ggx --size 8 --exposure 1
expect_error 2 "--exposure applies only to PNG" "$IBL" synth constant out.exr --size 8 --exposure 1
expect_ok "$IBL" filter good.exr f.png --kernel ggx --size 8 --exposure -1 --quiet
expect_ok "$IBL" filter good.exr f0.png --kernel ggx --size 8 --quiet
cmp -s f.png f0.png && die "filter --exposure -1 changed nothing in the PNG"
ok "filter --exposure darkens its PNG"
rm -f f.png f0.png
expect_ok "$IBL" synth axes --help
grep -q "+X red" "$LOG/stdout" || die "synth --help does not say which colour marks which axis"
expect_ok "$IBL" synth axes axes.exr --size 32 --quiet
expect_ok oiiotool --info -v axes.exr
grep -q "ibl:synthAxes.*+X red" "$LOG/stdout" || die "the axes probe's metadata has no legend"
rm -f axes.exr

step "one bad-pixel policy: every subcommand that computes from a probe refuses NaN alike (exit 1)"
oiiotool --pattern constant:color=nan,nan,nan 64x32 3 -d float -o allnan.exr || die "oiiotool could not make allnan.exr"
nan_message="nan.exr: 3 NaN and 0 Inf values, first at pixel (12, 7); use --bad-pixels black|abs|box3"
for cmd in "convert nan.exr out.exr --to vstrip" "filter nan.exr out.exr --kernel irradiance --size 8" \
    "filter nan.exr out_%d.exr --kernel ggx --size 8 --mips 2" "sh nan.exr" "sh nan.exr --json" \
    "integrate nan.exr --normal 0,1,0"; do
    # shellcheck disable=SC2086
    expect_error 1 "$nan_message" "$IBL" $cmd
    [ "$(sed 's/^ibl [a-z]*: //' "$LOG/stderr")" = "$nan_message" ] || die "not the same message: $(cat "$LOG/stderr")"
    expect_error 2 "--bad-pixels: unknown policy 'maybe' (expected error, black, abs or box3)" "$IBL" $cmd --bad-pixels maybe
done
expect_error 1 "allnan.exr: 6144 NaN" "$IBL" sh allnan.exr --json
expect_error 1 "allnan.exr: 6144 NaN" "$IBL" filter allnan.exr out.exr --kernel phong --size 8
run "$IBL" filter nan.exr fixed_f.exr --kernel irradiance --size 8 --bad-pixels box3
[ $RC -eq 0 ] && grep -qF "nan.exr: replaced 3 NaN, 0 Inf and 0 negative values (--bad-pixels policy)" "$LOG/stderr" ||
    die "filter --bad-pixels box3: exit $RC"
ok "filter --bad-pixels box3 repairs with a warning"
rm -f fixed_f.exr
run "$IBL" sh nan.exr --bad-pixels black --json
[ $RC -eq 0 ] && grep -q '"coefficients"' "$LOG/stdout" || die "sh --bad-pixels black: exit $RC"
ok "sh --bad-pixels black projects the repaired probe"
# Every subcommand that computes from a probe has the option (one helper
# declares it, so presence is what can go wrong).
for sub in convert filter sh integrate "bench integrate"; do
    # shellcheck disable=SC2086
    "$IBL" $sub --help | grep -q -- "--bad-pixels" || die "ibl $sub has no --bad-pixels"
done
ok "--bad-pixels in convert, filter, sh, integrate and bench integrate"

step "numbers that do not fit, directions that overflow, too few samples"
expect_error 2 "value (1e+39, 0, 0) must be finite, non-negative and fit a float" "$IBL" synth constant out.exr --value 1e39,0,0
expect_error 2 "fit a float" "$IBL" synth cap out.exr --radiance 4e38
run "$IBL" integrate good.exr --method reference --normal 1e300,1e300,0 --json
[ $RC -eq 0 ] || die "--normal 1e300,1e300,0: exit $RC"
grep -q '"normal":\[0.7071067811865475,0.7071067811865475,0.0\]' "$LOG/stdout" || die "not normalised: $(cat "$LOG/stdout")"
ok "--normal 1e300,1e300,0 is the unit normal (0.707, 0.707, 0)"
expect_error 2 "--normal: the direction must not be zero" "$IBL" integrate good.exr --normal 0,0,0
expect_error 2 "--view: the direction must not be zero" "$IBL" integrate good.exr --normal 0,1,0 --view 0,0,0
printf 'nx,ny,nz,vx,vy,vz\n0,0,0,0,1,0\n' >zero.csv
expect_error 1 "zero.csv line 2 (query 1): zero-length direction" "$IBL" integrate good.exr --queries zero.csv
rm -f zero.csv
for sampler in sobol random; do
    run "$IBL" integrate good.exr --method cosine --samples 1 --sampler $sampler --normal 0,1,0
    [ $RC -eq 0 ] || die "--samples 1: exit $RC"
    grep -q '^stderr  nan nan nan$' "$LOG/stdout" || die "--samples 1 --sampler $sampler: $(grep stderr "$LOG/stdout")"
    grep -qF "warning: standard error unknown" "$LOG/stderr" || die "--samples 1: no note on stderr"
    ok "--samples 1 --sampler $sampler: stderr nan, with a note"
done
run "$IBL" integrate good.exr --method cosine --samples 1 --normal 0,1,0 --json -q
grep -q '"stderr":\[null,null,null\]' "$LOG/stdout" || die "--json: $(cat "$LOG/stdout")"
ok "--samples 1 --json: stderr null"

step "kernel parameters outside the fast path's accurate range; --report --max-error"
expect_error 2 "--exponent 1e-3: the fast method is accurate for exponents >= 1 only" \
    "$IBL" filter good.exr out.exr --kernel phong --exponent 1e-3 --size 8
expect_ok "$IBL" filter good.exr wide.exr --kernel phong --exponent 1e-3 --size 4 --method reference -q
expect_same_integral good.exr wide.exr 1e-3  # a normalised lobe of a constant probe is the constant
rm -f wide.exr
expect_error 2 "--max-error needs --report" "$IBL" filter good.exr out.exr --kernel gauss --size 8 --max-error 0.01
expect_ok "$IBL" synth cap cap.exr --size 64 --radiance 10 --sky 0.1 --half-angle 20 -q
expect_error 1 "out.exr: rms relative error" "$IBL" filter cap.exr out.exr --kernel gauss --sharpness 30 --size 8 \
    --report --max-error 1e-12 -q
grep -q '"rms_rel_error"' "$LOG/stdout" || die "--max-error: the report line was not printed"
expect_error 1 "(mip level " "$IBL" filter cap.exr out_%d.exr --kernel ggx --size 16 --mips 3 --report --max-error 1e-12 -q
expect_ok "$IBL" filter cap.exr out.exr --kernel gauss --sharpness 30 --size 8 --report --max-error 0.5 -q
expect_file out.exr
rm -f out.exr cap.exr

step "channels and alpha"
oiiotool --pattern constant:color=0.5,0.25 64x32 2 --chnames R,G -d float -o rg.exr || die "oiiotool rg.exr"
expect_error 1 "rg.exr: no R, G, B or Y channels (channels: R, G); one channel is read as grey, two as grey + alpha (A)" \
    "$IBL" info rg.exr
if command -v python3 >/dev/null; then
    # RGB 128, alpha 128, unassociated as PNG stores it: radiance is the sRGB decode of 128 (0.2158).
    python3 - <<'PY' || die "python3 could not write alpha.png"
import struct, zlib
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
raw = b"".join(b"\0" + bytes([128, 128, 128, 128]) * 64 for _ in range(32))
open("alpha.png", "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 64, 32, 8, 6, 0, 0, 0)) +
                            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
PY
    j=$(info_json alpha.png)
    read -r m0 m1 m2 <<<"$(json_array "$j" mean)"
    near "$m0" 0.2158 0.01 && near "$m1" 0.2158 0.01 && near "$m2" 0.2158 0.01 || die "alpha.png mean ($m0 $m1 $m2)"
    ok "8-bit PNG RGB 128 alpha 128 reads as 0.2158 (alpha not applied)"
    # libpng's own "libpng error: ..." line is not printed: one line.
    head -c 100 alpha.png >badcrc.png
    printf 'IDAT\0\0\0\1' >>badcrc.png
    expect_error 1 "badcrc.png" "$IBL" info badcrc.png
    python3 - <<'PY' || die "python3 could not write crc.png"
import struct, zlib
def chunk(t, d, crc=None):
    return struct.pack(">I", len(d)) + t + d + struct.pack(">I", (zlib.crc32(t + d) if crc is None else crc) & 0xffffffff)
raw = b"".join(b"\0" + bytes([128, 128, 128]) * 64 for _ in range(32))
open("crc.png", "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 64, 32, 8, 2, 0, 0, 0)) +
                          chunk(b"IDAT", zlib.compress(raw), crc=1) + chunk(b"IEND", b""))
PY
    expect_error 1 "crc.png: " "$IBL" convert crc.png out.exr --to vstrip
    grep -qF "CRC error" "$LOG/stderr" || die "the message lost libpng's reason"
    rm -f alpha.png badcrc.png crc.png
else
    echo "   skip: no python3 to write the PNG files"
fi
rm -f rg.exr allnan.exr

step "an existing output is not clobbered by a failing run"
expect_error 1 "nan.exr" "$IBL" convert nan.exr existing.exr --to latlong
expect_error 2 "--size" "$IBL" convert good.exr existing.exr --to latlong --size 0

step "inputs unchanged after successful runs"
expect_ok "$IBL" convert good.exr out.exr --to vstrip
expect_ok "$IBL" info nan.exr
expect_ok "$IBL" convert nan.exr fixed.exr --to latlong --bad-pixels black
[ "$inputs_sum" = "$(sha256sum good.exr nan.exr square.exr existing.exr)" ] || die "an input file changed"
ok "inputs unchanged (sha256)"

finish
