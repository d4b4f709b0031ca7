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
