#!/usr/bin/env bash
# The fast filter path's worst texel over the levels of a 5-level chain
# (linear mapping: p = 0.25, 0.5, 0.75, 1) for phong, gauss and ggx at each
# face size, from the Blender probes: the --report rms, max (RGB norm
# relative to the reference's) and max channel error relative to the
# texel's luminance, where the max is, and the filter's time. Every texel is
# measured up to 64^2 faces, a stratified sample plus the hardest texels
# above (filter.h FilterReport). Goal (issue 15): max channel <= 2%, rms <=
# 0.5%; cells over either are marked with *.
#   bash bench/filter_chain_accuracy.sh build/tools/ibl [scratch-dir] [sizes] [probes] [kernels] [roughnesses]
# sizes: face sizes (default "16 32 64 128 256"); probes: names of
# /usr/share/blender/datafiles/studiolights/world/*.exr (default all);
# kernels: default "phong gauss ggx"; roughnesses: default "0.25 0.5 0.75 1".
# The level's parameter is the chain's (filter.h mipLevelOptions): ggx
# roughness p; phong exponent and gauss sharpness 1 / w^2 with w the GGX
# lobe width at p. phong below exponent 1 (p = 1) is refused by the CLI's
# fast path for single maps, so it is measured as level 1 of a 2-level
# chain (the same options). The reference is exhaustive, so a 64^2 run
# takes ~35 s: run the small sizes on every probe and the large ones on
# the worst (nice -n 10 on a shared machine).
set -euo pipefail
ibl=${1:-build/tools/ibl}
dir=${2:-$(mktemp -d)}
sizes=${3:-"16 32 64 128 256"}
probes=${4:-"city courtyard forest interior night studio sunrise sunset"}
kernels=${5:-"phong gauss ggx"}
roughnesses=${6:-"0.25 0.5 0.75 1"}
root=/usr/share/blender/datafiles/studiolights/world
mkdir -p "$dir"
field() { grep -o "\"$1\": [^,}]*" | head -1 | sed 's/.*: //; s/"//g'; }
at() { grep -o '"max_at": \[[0-9]*, [0-9]*\]' | head -1 | sed 's/.*\[//; s/\]//; s/ //'; }
echo "| probe | kernel | p | face | path | rms % | max % | max channel % | max at | seconds |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for name in $probes; do
    p="$root/$name.exr"
    [ -s "$p" ] || { echo "no probe $p (apt-get install blender-data)"; exit 1; }
    for kernel in $kernels; do
        for r in $roughnesses; do
            # the lobe width of filter.h filterKernelWidthRad at GGX p, 1 / w^2
            inv=$(awk -v p="$r" 'BEGIN{w = 2 * p * p * sqrt(sqrt(2) - 1); printf "%.9g", 1 / (w * w)}')
            for size in $sizes; do
                case $kernel in
                    ggx) args=(--roughness "$r") ;;
                    gauss) args=(--sharpness "$inv") ;;
                    phong) args=(--exponent "$inv") ;;
                esac
                if [ "$kernel" = phong ] && awk -v e="$inv" 'BEGIN{exit !(e < 1)}'; then
                    json=$("$ibl" filter "$p" "$dir/out_%d.exr" --kernel phong --mips 2 --size $((2 * size)) \
                        --to vstrip --report --quiet | grep '"mip_level": 1')
                else
                    json=$("$ibl" filter "$p" "$dir/out.exr" --kernel "$kernel" "${args[@]}" --size "$size" \
                        --to vstrip --report --quiet)
                fi
                rms=$(field rms_rel_error <<< "$json")
                mx=$(field max_rel_error <<< "$json")
                mc=$(field max_channel_rel_error <<< "$json")
                flag=$(awk -v a="$rms" -v c="$mc" 'BEGIN{print (a > 0.005 || c > 0.02) ? " *" : ""}')
                printf '| %s | %s | %s | %s | %s | %.2f | %.2f | %.2f%s | %s | %.3f |\n' "$name" "$kernel" "$r" \
                    "$size" "$(field path <<< "$json")" "$(awk -v v="$rms" 'BEGIN{print 100 * v}')" \
                    "$(awk -v v="$mx" 'BEGIN{print 100 * v}')" "$(awk -v v="$mc" 'BEGIN{print 100 * v}')" "$flag" \
                    "$(at <<< "$json")" "$(field seconds <<< "$json")"
            done
        done
    done
done
