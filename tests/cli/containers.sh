# GPU container outputs (issue 13): .ktx, .ktx2 and .dds imply a cube map
# with its mip chain in one file; --pixel-format picks the texels; --format
# contradicting the extension, --to another layout, and texel formats a
# container cannot hold are one-line errors that write nothing. The
# containers' contents are checked by their independent readers in
# tests/test_gpu_containers.cpp; here the command lines.
TESTS=$(cd "$(dirname "$0")/.." && pwd)  # before lib.sh changes folder
source "$(dirname "$0")/lib.sh"

# u32le FILE OFFSET: the little-endian 32-bit word at OFFSET.
u32le() { od -An -tu4 -j "$2" -N4 "$1" | tr -d ' '; }

step "inputs"
make_constant c.exr 64x32 0.5,0.25,2

step "the extension picks the container and implies a cube map (no --to)"
expect_ok "$IBL" convert c.exr cube.ktx2 --size 16 -q
expect_file cube.ktx2
[ "$(head -c 12 cube.ktx2 | od -An -tx1 | tr -d ' \n')" = "ab4b5458203230bb0d0a1a0a" ] || die "cube.ktx2: not a KTX 2 identifier"
[ "$(u32le cube.ktx2 12)" = 97 ] || die "cube.ktx2: vkFormat $(u32le cube.ktx2 12), expected 97 (R16G16B16A16_SFLOAT, the default)"
[ "$(u32le cube.ktx2 20)" = 16 ] || die "cube.ktx2: pixelWidth $(u32le cube.ktx2 20), expected 16"
[ "$(u32le cube.ktx2 36)" = 6 ] || die "cube.ktx2: faceCount $(u32le cube.ktx2 36), expected 6"
ok "cube.ktx2: KTX 2, RGBA16F, 16 x 16, six faces"
grep -qa "ibl:source" cube.ktx2 || die "cube.ktx2: no ibl:source key"
grep -qa "KTXwriter" cube.ktx2 || die "cube.ktx2: no KTXwriter key"
ok "cube.ktx2: KTXwriter and ibl:source keys"
expect_ok "$IBL" convert c.exr cube.ktx --size 8 --pixel-format rgb9e5 -q
[ "$(u32le cube.ktx 28)" = $((0x8C3D)) ] || die "cube.ktx: glInternalFormat $(u32le cube.ktx 28), expected GL_RGB9_E5"
ok "cube.ktx: GL_RGB9_E5"
expect_ok "$IBL" convert c.exr cube.dds --size 8 --pixel-format r11g11b10f -q
[ "$(head -c 4 cube.dds)" = "DDS " ] || die "cube.dds: no DDS magic"
[ "$(u32le cube.dds 128)" = 26 ] || die "cube.dds: DXGI format $(u32le cube.dds 128), expected 26 (R11G11B10_FLOAT)"
ok "cube.dds: DX10 R11G11B10_FLOAT"

step "a GGX mip chain in one file"
expect_ok "$IBL" filter c.exr ggx.ktx2 --kernel ggx --mips 5 --size 16 -q
[ "$(u32le ggx.ktx2 40)" = 5 ] || die "ggx.ktx2: levelCount $(u32le ggx.ktx2 40), expected 5"
grep -qa "ibl:roughness\[4\]" ggx.ktx2 || die "ggx.ktx2: no per-level roughness key"
grep -qa "ibl:filterKernel" ggx.ktx2 || die "ggx.ktx2: no ibl:filterKernel key"
ok "ggx.ktx2: 5 levels, ibl:roughness[k] per level, the kernel"
expect_ok "$IBL" filter c.exr ggx.dds --kernel ggx --mips 3 --size 8 -q
[ "$(u32le ggx.dds 28)" = 3 ] || die "ggx.dds: dwMipMapCount $(u32le ggx.dds 28), expected 3"
ok "ggx.dds: 3 mip levels"

step "every face of every level of the KTX 2 chain equals the EXR chain of the same command"
KTX_PARSE=${IBL_KTX_PARSE:-/usr/local/lib/ibl-node/node_modules/ktx-parse/dist/index.mjs}
if [ -f "$KTX_PARSE" ] && command -v node >/dev/null; then
    oiiotool --pattern noise:type=uniform:min=0.5:max=2 64x32 3 -d float -o noisy.exr >/dev/null || die "oiiotool noise"
    expect_ok "$IBL" filter noisy.exr chain.ktx2 --kernel ggx --mips 3 --size 16 -q
    expect_ok "$IBL" filter noisy.exr chain.exr --kernel ggx --mips 3 --size 16 -q
    mkdir -p levels
    node "$TESTS/ktx2_dump.mjs" "$KTX_PARSE" chain.ktx2 levels >/dev/null || die "ktx-parse cannot read chain.ktx2"
    # the mean RGB of each GL face slot of each level, decoding binary16 by its definition
    node --input-type=module -e '
      import { readFileSync } from "node:fs";
      const half = (h) => { const e = (h >> 10) & 31, m = h & 1023, s = h >> 15 ? -1 : 1;
        return s * (e ? Math.pow(2, e - 15) * (1 + m / 1024) : Math.pow(2, -14) * m / 1024); };
      for (let k = 0; k < 3; ++k) {
        const b = readFileSync(`levels/level${k}.bin`), n = 16 >> k;
        for (let slot = 0; slot < 6; ++slot) {
          const sum = [0, 0, 0];
          for (let t = 0; t < n * n; ++t)
            for (let c = 0; c < 3; ++c) sum[c] += half(b.readUInt16LE(((slot * n * n + t) * 4 + c) * 2));
          console.log(k, slot, ...sum.map((x) => x / (n * n)));
        }
      }' >"$LOG/ktx_means" || die "node could not decode the levels"
    ours=(0 1 2 3 5 4)  # GL slot -> our face: our +Z is GL's -Z
    while read -r k slot r g b; do
        n=$((16 >> k))
        want=$(oiiotool chain.exr --subimage "$k" --cut "${n}x${n}+0+$((ours[slot] * n))" --printstats 2>/dev/null |
            sed -n 's/.*Stats Avg: \([^ ]*\) \([^ ]*\) \([^ ]*\).*/\1 \2 \3/p')
        [ -n "$want" ] || die "oiiotool could not read level $k of chain.exr"
        read -r wr wg wb <<<"$want"
        # binary16 keeps 2^-11 of each value; oiiotool prints 6 decimals
        for pair in "$r $wr" "$g $wg" "$b $wb"; do
            near $pair 1e-3 || die "level $k slot $slot: KTX 2 mean $pair (ktx2, exr) differ"
        done
    done <"$LOG/ktx_means"
    [ "$(wc -l <"$LOG/ktx_means")" -eq 18 ] || die "expected 18 faces (3 levels x 6)"
    ok "chain.ktx2: 3 levels x 6 faces equal chain.exr's faces in GL order (mean RGB within 1e-3)"
else
    echo "   skipped: $KTX_PARSE or node is missing (make setup installs ktx-parse with npm)"
fi

step "ibl info reads .ktx, .ktx2 and .dds: container, format, faces, levels, key/value data"
expect_ok "$IBL" info ggx.ktx2
grep -q "^container: *KTX 2.0, VK_FORMAT_R16G16B16A16_SFLOAT (rgba16f), cube map of 6 faces 16 x 16, 5 mip levels" "$LOG/stdout" ||
    die "info ggx.ktx2: no container line"
grep -q "KTXorientation = rd" "$LOG/stdout" || die "info ggx.ktx2: no KTXorientation"
grep -q "ibl:roughness\[4\] = 1" "$LOG/stdout" || die "info ggx.ktx2: no ibl:roughness[4]"
grep -q "^levels: *5 (this is level 0" "$LOG/stdout" || die "info ggx.ktx2: no level list"
grep -q "level 2 .*4 x 24" "$LOG/stdout" || die "info ggx.ktx2: no size of level 2"
grep -q "^layout: *vstrip (KTX 2.0 cube map)" "$LOG/stdout" || die "info ggx.ktx2: the layout is not the container's cube"
ok "info ggx.ktx2: KTX 2.0, RGBA16F, 6 faces of 16, 5 levels, KTXorientation, ibl:roughness[4]"
j=$(info_json ggx.ktx2 --level 3)
grep -q '"container":{"container":"KTX 2.0","pixelFormat":"rgba16f","formatName":"VK_FORMAT_R16G16B16A16_SFLOAT","width":16,"height":16,"faces":6,"levels":5' "$j" ||
    die "info --json ggx.ktx2: no container object"
grep -q '"level":3' "$j" || die "info --json --level 3: which level is not said"
grep -q '"width":2' "$j" || die "info --json --level 3 did not read level 3"
grep -q '"ibl:roughness":"0.75"' "$j" || die "info --json --level 3: level 3's roughness is not its ibl:roughness"
ok "info --json ggx.ktx2 --level 3: container object, level 3 (2 x 12), its roughness"
expect_ok "$IBL" info cube.ktx
grep -q "^container: *KTX 1.1, GL_RGB9_E5 (rgb9e5), cube map of 6 faces 8 x 8, 1 mip level$" "$LOG/stdout" || die "info cube.ktx: no container line"
grep -q "KTXorientation = S=r,T=d" "$LOG/stdout" || die "info cube.ktx: no KTXorientation"
ok "info cube.ktx: KTX 1.1, GL_RGB9_E5"
expect_ok "$IBL" info ggx.dds
grep -q "^container: *DDS (DX10), DXGI_FORMAT_R16G16B16A16_FLOAT (rgba16f), cube map of 6 faces 8 x 8, 3 mip levels" "$LOG/stdout" ||
    die "info ggx.dds: no container line"
grep -q "^key/value: *none" "$LOG/stdout" || die "info ggx.dds: DDS key/value data not said to be absent"
ok "info ggx.dds: DDS (DX10), 3 levels, no key/value data"

expect_ok "$IBL" dfg dfg.ktx2 --size 16
expect_ok "$IBL" info dfg.ktx2
grep -q "^container: *KTX 2.0, VK_FORMAT_R16G16B16A16_SFLOAT (rgba16f), 2D texture 16 x 16, 1 mip level" "$LOG/stdout" ||
    die "info dfg.ktx2: no container line for the 2D texture"
grep -q "a 2D texture, not a probe" "$LOG/stdout" || die "info dfg.ktx2: not said to be a 2D texture"
grep -q "ibl:dfg" "$LOG/stdout" || die "info dfg.ktx2: no ibl:dfg key"
ok "info dfg.ktx2: a 2D texture described (container, size, keys), not refused as an unknown layout"

step "a container is a probe input: convert x.ktx2 y.exr gives the EXR back"
oiiotool --pattern noise:type=uniform:min=0.5:max=2 64x32 3 -d float -o noisy_in.exr >/dev/null || die "oiiotool noise"
expect_ok "$IBL" convert noisy_in.exr ref.exr --to vstrip --size 16 -q
expect_ok "$IBL" convert ref.exr ref32.ktx2 --pixel-format rgba32f -q
expect_ok "$IBL" convert ref32.ktx2 back.exr --to vstrip -q
expect_similar back.exr ref.exr 0
expect_ok "$IBL" convert ref.exr ref16.dds -q
expect_ok "$IBL" convert ref16.dds back16.exr --to vstrip -q
expect_similar back16.exr ref.exr 2e-3
expect_ok "$IBL" convert ref.exr ref11.ktx --pixel-format r11g11b10f -q
expect_ok "$IBL" convert ref11.ktx back11.exr --to vstrip -q
expect_similar back11.exr ref.exr 4e-2
expect_ok "$IBL" filter ggx.ktx2 lvl2.exr --kernel ggx --roughness 0.5 --to vstrip --level 2 -q
expect_ok "$IBL" convert ggx.ktx2 lvl0.exr --to vstrip -q
grep -q "read mip level 0 of its 5 levels" "$LOG/stderr" || die "reading level 0 of a chain passes without a word"
ok "reading level 0 of a container chain warns, naming --level"

step "truncated and corrupt containers: one line naming the file and the problem"
head -c 60 ggx.ktx2 >short.ktx2
expect_error 1 "short.ktx2: the KTX 2 header is truncated" "$IBL" info short.ktx2
size=$(stat -c %s ggx.ktx2)
head -c $((size - 10)) ggx.ktx2 >cut.ktx2
expect_error 1 "cut.ktx2: level 0" "$IBL" info cut.ktx2
cp ggx.ktx2 faces.ktx2
printf '\005' | dd of=faces.ktx2 bs=1 seek=36 conv=notrunc status=none
expect_error 1 "faces.ktx2: 5 faces (1 or 6 are read)" "$IBL" convert faces.ktx2 out.exr --to vstrip
head -c 140 ggx.dds >short.dds
expect_error 1 "short.dds: the DDS DX10 header is truncated" "$IBL" info short.dds
size=$(stat -c %s cube.ktx)
head -c $((size - 4)) cube.ktx >cut.ktx
expect_error 1 "cut.ktx: level 0" "$IBL" info cut.ktx

step "clamping is reported as for half EXR"
make_constant hot.exr 64x32 1e6,0.5,0.5
expect_ok "$IBL" convert hot.exr hot.ktx2 --size 4 --pixel-format r11g11b10f -q
grep -q "above the r11g11b10f maximum 65024 were clamped" "$LOG/stderr" || die "no clamping warning"
ok "hot.ktx2: '$(head -n1 "$LOG/stderr")'"

step "refusals: one line, non-zero exit, nothing written"
expect_error 2 "contradicts the extension '.png'" "$IBL" convert c.exr out.png --to latlong --format exr
expect_error 2 "contradicts the extension '.ktx2'" "$IBL" convert c.exr out.ktx2 --format exr
expect_error 2 "contradicts the extension '.exr'" "$IBL" filter c.exr out.exr --kernel ggx --format ktx2
expect_error 2 "contradicts the extension '.hdr'" "$IBL" synth constant out.hdr --format png
expect_error 2 "--to latlong does not apply" "$IBL" convert c.exr out.ktx2 --to latlong
expect_error 2 "DDS holds rgba16f, rgba32f or r11g11b10f" "$IBL" convert c.exr out.dds --pixel-format rgbm
expect_error 2 "--pixel-format applies only to .ktx, .ktx2 and .dds" "$IBL" convert c.exr out.exr --to vstrip --pixel-format rgba16f
expect_error 2 "unknown format 'rgb565'" "$IBL" filter c.exr out.ktx2 --kernel ggx --pixel-format rgb565
expect_error 2 "--to is required" "$IBL" convert c.exr out.exr

step "--help names the option on every subcommand that writes probes"
for sub in convert filter synth; do
    run "$IBL" "$sub" --help
    grep -q -- "--pixel-format" "$LOG/stdout" || die "ibl $sub --help does not list --pixel-format"
    grep -q "ktx2" "$LOG/stdout" || die "ibl $sub --help does not name ktx2"
    ok "ibl $sub --help: --pixel-format, ktx2"
done

finish
