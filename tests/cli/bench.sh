# ibl bench integrate: a tiny sweep (one analytic probe, two BRDFs, two
# sample counts, 8 queries) writes results.csv with the documented columns
# and numbers in every row, a PNG and summary.md; errors are one line and
# leave nothing behind.
source "$(dirname "$0")/lib.sh"

step "ibl bench --help names the integrate bench and its options"
expect_ok "$IBL" bench --help
grep -qE '^ +integrate +[A-Za-z]' "$LOG/stdout" || die "ibl bench --help does not list 'integrate'"
ok "bench lists integrate"
expect_ok "$IBL" bench integrate --help
for opt in --probes --quick --out --brdfs --methods --samplers --samples --sh-orders --cube-sizes --queries --threads; do
    grep -q -- "$opt" "$LOG/stdout" || die "ibl bench integrate --help does not mention $opt"
done
ok "bench integrate --help names its options"

step "a tiny bench on a linear probe"
expect_ok "$IBL" synth linear lin.exr --size 64 --quiet
expect_ok "$IBL" bench integrate --probes lin.exr --brdfs lambert,ggx:0.3 --samples 4,16 --sh-orders 2 \
    --cube-sizes 8 --queries 8 --out out --quiet
csv=out/results.csv
expect_file "$csv"
header=$(head -n1 "$csv")
case "$header" in
"probe,brdf,method,samples,seconds_per_query,rel_rms_error" | "probe,brdf,method,samples,seconds_per_query,rel_rms_error,"*) ;;
*) die "results.csv header is '$header'" ;;
esac
ok "header: $header"

# 2 BRDFs x (6 MC methods x 2 samplers x 2 sample counts + sh + prefiltered)
rows=$(($(wc -l <"$csv") - 1))
[ "$rows" -eq 52 ] || die "results.csv has $rows rows (expected 52)"
bad=$(awk -F, 'NR > 1 {
    num = "^[-+]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][-+]?[0-9]+)?$";
    if (NF < 6 || $1 != "lin" || ($2 != "lambert" && $2 != "ggx:0.3") || $4 !~ /^[0-9]+$/ || $4 < 1 ||
        $5 !~ num || $5 <= 0 || $6 !~ num || $6 < 0) print NR": "$0 }' "$csv" | head -n3)
[ -z "$bad" ] || die "bad rows in results.csv: $bad"
ok "$rows rows, every number parses (seconds > 0, error >= 0)"
for m in uniform/random uniform/sobol cosine/random cosine/sobol brdf/random brdf/sobol env/random env/sobol \
    mis/random mis/sobol product/random product/sobol sh prefiltered; do
    n=$(awk -F, -v m="$m" 'NR > 1 && $3 == m' "$csv" | wc -l)
    want=4
    [ "$m" = sh ] || [ "$m" = prefiltered ] && want=2
    [ "$n" -eq "$want" ] || die "method $m has $n rows (expected $want)"
done
ok "every method has a row per BRDF and setting"

# The error column is the error: SH order 2 holds a linear probe, and the
# Lambert convolution of it is exact, so what remains is the texel
# discretisation of the 64x32 image (~1e-4).
e=$(awk -F, 'NR > 1 && $2 == "lambert" && $3 == "sh" { print $6 }' "$csv")
awk -v e="$e" 'BEGIN { exit !(e < 0.01) }' || die "sh on a linear probe, lambert: rel_rms $e (expected < 1%)"
ok "sh order 2 on a linear probe, lambert: rel_rms $e"

[ "$(head -c 8 out/error_vs_time.png | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] ||
    die "out/error_vs_time.png is not a PNG"
ok "error_vs_time.png is a PNG"
expect_file out/summary.md
grep -q '^| lin | lambert |' out/summary.md || die "summary.md has no row for lin, lambert"
grep -q 'rel_rms = sqrt' out/summary.md || die "summary.md does not define rel_rms"
ok "summary.md has the table and the definitions"
left=$(ls -A out | tr '\n' ' ')
[ "$left" = "error_vs_time.png results.csv summary.md " ] || die "out holds '$left'"
ok "no temporary file left: $left"

step "errors"
expect_error 1 "missing.exr" "$IBL" bench integrate --probes lin.exr,missing.exr --out out2 --queries 8
expect_error 2 "--brdfs" "$IBL" bench integrate --probes lin.exr --brdfs bogus --out out2
expect_error 2 "oracle" "$IBL" bench integrate --probes lin.exr --methods reference --out out2
expect_error 2 "synth:bogus" "$IBL" bench integrate --probes synth:bogus --out out2
expect_error 2 "--samples" "$IBL" bench integrate --probes lin.exr --samples 0 --out out2
expect_error 2 "subcommand" "$IBL" bench
finish
