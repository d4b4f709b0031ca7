# ibl dfg: the split-sum DFG table as EXR, 16-bit PNG, KTX / KTX 2 2D
# textures and a C/C++ header; row orders; usage errors. The values are
# checked against dfgTable and an independent quadrature in
# tests/test_dfg.cpp (DfgExport); here the command lines and file shapes.
source "$(dirname "$0")/lib.sh"

u32le() { od -An -tu4 -j "$2" -N4 "$1" | tr -d ' '; }
# pixel X Y FILE: "r g b" of one pixel (oiiotool, an independent reader)
pixel() { oiiotool "$3" --cut "1x1+$1+$2" --printstats 2>/dev/null | awk '/Avg:/ { print $3, $4, $5; exit }'; }

step "EXR: N x N, R = A, G = B, B = 0; --layout filament flips the rows"
expect_ok "$IBL" dfg g.exr --size 16 -q
expect_ok "$IBL" dfg f.exr --size 16 --layout filament -q
expect_file g.exr
[ "$(oiiotool --info g.exr | grep -o '16 x  *16')" != "" ] || die "g.exr is not 16 x 16: $(oiiotool --info g.exr)"
ok "g.exr is 16 x 16"
top=$(pixel 5 0 g.exr) bottom=$(pixel 5 15 f.exr)
[ -n "$top" ] && [ "$top" = "$bottom" ] || die "row 0 of the gltf layout ($top) is not row 15 of the filament layout ($bottom)"
ok "row 0 (gltf) = row 15 (filament): $top"
read -r a b c <<<"$top"
near "$c" 0 0 0 || die "blue is $c, not 0"
# at p = 1/32 the lobe is nearly a mirror: A + B is within 1e-3 of 1 at NoV = 11/32
near "$(awk -v a="$a" -v b="$b" 'BEGIN { print a + b }')" 1 1e-3 || die "A + B = $a + $b at p = 1/32"
ok "A + B ~ 1 at p = 1/32, blue 0"

step "--multiscatter: R = B, G = A + B"
expect_ok "$IBL" dfg ms.exr --size 16 --multiscatter -q
read -r r g _ <<<"$(pixel 5 0 ms.exr)"
near "$r" "$b" 1e-7 || die "multiscatter R $r, B was $b"
# oiiotool prints 6 decimals: A and B are each within 5e-7 of their floats
near "$g" "$(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.9g", a + b }')" 0 1.5e-6 || die "multiscatter G $g"
ok "multiscatter R = B, G = A + B"

step "16-bit PNG (linear) by default for .png"
expect_ok "$IBL" dfg t.png --size 16 -q
[ "$(od -An -tu1 -j 24 -N1 t.png | tr -d ' ')" = 16 ] || die "t.png bit depth $(od -An -tu1 -j 24 -N1 t.png)"
ok "t.png has 16 bits per channel"

step "KTX 2 and KTX: one 2D texture, one level"
expect_ok "$IBL" dfg t.ktx2 --size 32 --pixel-format rgba32f -q
[ "$(u32le t.ktx2 12)" = 109 ] || die "t.ktx2 vkFormat $(u32le t.ktx2 12), expected 109 (R32G32B32A32_SFLOAT)"
[ "$(u32le t.ktx2 24)" = 32 ] && [ "$(u32le t.ktx2 36)" = 1 ] && [ "$(u32le t.ktx2 40)" = 1 ] ||
    die "t.ktx2: height $(u32le t.ktx2 24), faces $(u32le t.ktx2 36), levels $(u32le t.ktx2 40)"
ok "t.ktx2: 32 x 32, one face, one level"
expect_ok "$IBL" dfg t.ktx --size 8 -q
[ "$(u32le t.ktx 28)" = $((0x881A)) ] && [ "$(u32le t.ktx 52)" = 1 ] || die "t.ktx: format $(u32le t.ktx 28), faces $(u32le t.ktx 52)"
ok "t.ktx: GL_RGBA16F, one face"
grep -qa "ibl:dfgAxes" t.ktx2 || die "t.ktx2: no ibl:dfgAxes key"
ok "t.ktx2 states its axes"

step "C/C++ header: compiles as C99 and C++, holds N x N x 2 floats"
expect_ok "$IBL" dfg dfg_table.h --size 8 -q
grep -q "kIblDfgSize = 8" dfg_table.h || die "no kIblDfgSize = 8"
grep -q "NoV = (i + 0.5)" dfg_table.h || die "no axis comment"
printf '#include <stdio.h>\n#include "dfg_table.h"\nint main(void) { printf("%%d %%d\\n", kIblDfgSize, (int)(sizeof kIblDfg / sizeof kIblDfg[0])); return 0; }\n' > use.c
cc -std=c99 -Wall -Werror use.c -o use_c || die "the header does not compile as C99"
[ "$(./use_c)" = "8 128" ] || die "C program printed $(./use_c)"
c++ -x c++ -std=c++17 -Wall -Werror use.c -o use_cpp || die "the header does not compile as C++"
[ "$(./use_cpp)" = "8 128" ] || die "C++ program printed $(./use_cpp)"
ok "compiles as C and C++: 8 x 8 x 2 floats"
expect_ok "$IBL" dfg table.txt --format header --size 4 -q
grep -q "kIblDfgSize = 4" table.txt || die "--format header did not write a header"
ok "--format header"

step "usage errors write nothing"
expect_error 2 "outside [2, 1024]" "$IBL" dfg x.exr --size 1
expect_error 2 "unknown layout" "$IBL" dfg x.exr --layout unity
expect_error 2 "png16" "$IBL" dfg x.png --format png
expect_error 2 "png16" "$IBL" dfg x.hdr
expect_error 2 "rgba16f or rgba32f" "$IBL" dfg x.ktx2 --pixel-format rgbm
expect_error 2 "contradicts" "$IBL" dfg x.ktx --format exr
finish
