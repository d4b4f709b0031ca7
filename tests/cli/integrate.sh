# ibl integrate: closed forms through the command line (white furnace, a cap
# light), the CSV query form, the JSON form, the sun report, usage errors.
source "$(dirname "$0")/lib.sh"

pi=$(awk 'BEGIN { printf "%.17g", atan2(0, -1) }')

step "white furnace: constant 0.5, lambert albedo 0.8 -> Lo = 0.4 by every method"
expect_ok "$IBL" synth constant c.exr --value 0.5 --size 128 --quiet
# reference: exact up to the midpoint rule of max(0, n.w) over 128x64 texels
# (O(h^2) ~ 1e-4); MC: within 4 standard errors plus that.
for m in reference uniform cosine brdf env mis product sh prefiltered; do
    expect_ok "$IBL" integrate c.exr --brdf lambert --albedo 0.8 --method $m --samples 1024 --normal 0.3,1,0.2 --json --quiet
    v=$(json_array "$LOG/stdout" value | awk '{print $1}')
    s=$(json_array "$LOG/stdout" stderr | awk '{print $1}')
    tol=$(awk -v s="$s" 'BEGIN { printf "%.6g", 4 * s + 3e-4 }')
    near "$v" 0.4 0 "$tol" || die "$m: Lo = $v (stderr $s), want 0.4"
    ok "$m: Lo = $v (stderr $s)"
done

step "the default method is product"
expect_ok "$IBL" integrate c.exr --brdf ggx --normal 0,1,0 --json --quiet
grep -q '"method":"product"' "$LOG/stdout" || die "default method: $(cat "$LOG/stdout")"
ok "no --method: product"

step "cap light: 20-degree cap of 5 at +Y over black, lambert, n = +Y: Lo = 5 sin^2(20 deg)"
expect_ok "$IBL" synth cap cap.exr --direction 0,1,0 --half-angle 20 --radiance 5 --sky 0 --size 512 --quiet
want=$(awk -v pi="$pi" 'BEGIN { s = sin(20 * pi / 180); printf "%.9g", 5 * s * s }')
expect_ok "$IBL" integrate cap.exr --brdf lambert --method reference --normal 0,1,0 --json --quiet
v=$(json_array "$LOG/stdout" value | awk '{print $1}')
near "$v" "$want" 2e-3 || die "reference Lo = $v, closed form $want"
ok "reference Lo = $v (closed form $want)"

step "CSV queries: one row per query, in order, header first"
printf 'nx,ny,nz,vx,vy,vz\n0,1,0,0,1,0\n0,-1,0,0,-1,0\n1,0,0,1,1,0\n' >q.csv
expect_ok "$IBL" integrate cap.exr --brdf lambert --method reference --queries q.csv --quiet
[ "$(head -1 "$LOG/stdout")" = "r,g,b,stderr_r,stderr_g,stderr_b" ] || die "CSV header: $(head -1 "$LOG/stdout")"
[ "$(wc -l <"$LOG/stdout")" -eq 4 ] || die "expected 3 rows"
up=$(sed -n 2p "$LOG/stdout" | cut -d, -f1)
down=$(sed -n 3p "$LOG/stdout" | cut -d, -f1)
near "$up" "$want" 2e-3 || die "row 1 = $up"
near "$down" 0 0 1e-12 || die "row 2 (facing away from the cap) = $down"
ok "rows: $up, $down, $(sed -n 4p "$LOG/stdout" | cut -d, -f1)"

step "a sun is found, reported and integrated without noise"
expect_ok "$IBL" synth cap sun.exr --direction 0.3,1,0.2 --half-angle 0.135 --radiance 1e5 --sky 1 --size 1024 --quiet
expect_ok "$IBL" integrate sun.exr --brdf lambert --method reference --normal 0,1,0 --json --quiet
ref=$(json_array "$LOG/stdout" value | awk '{print $1}')
expect_ok "$IBL" integrate sun.exr --brdf lambert --method mis --samples 256 --normal 0,1,0 --json
grep -q "sun cap at" "$LOG/stderr" || die "no sun note on stderr"
grep -q '"suns":\[{' "$LOG/stdout" || die "no sun in the JSON"
v=$(json_array "$LOG/stdout" value | awk '{print $1}')
s=$(json_array "$LOG/stdout" stderr | awk '{print $1}')
# unbiased: within 4 standard errors (plus 1e-4 for the cap model against the texels)
near "$v" "$ref" 1e-4 "$(awk -v s="$s" 'BEGIN { print 4 * s }')" || die "mis with 256 samples: $v (stderr $s), reference $ref"
ok "mis 256 samples $v (stderr $s) vs reference $ref; $(grep -o 'sun cap at ([^)]*), half-angle [^,]*' "$LOG/stderr")"
expect_ok "$IBL" integrate sun.exr --brdf lambert --method mis --sun off --samples 256 --normal 0,1,0 --json --quiet
grep -q '"suns":\[\]' "$LOG/stdout" || die "--sun off still reports a sun"
ok "--sun off: no cap"

step "usage and input errors"
printf 'nx,ny,nz,vx,vy,vz\n0,1,0,0,1,0\n0,1,0,0,-1,0\n' >below.csv
expect_error 1 "below.csv line 3 (query 2): view below the horizon" "$IBL" integrate c.exr --queries below.csv
printf 'a,b\n' >bad.csv
expect_error 1 "bad.csv line 1" "$IBL" integrate c.exr --queries bad.csv
expect_error 1 "view below the horizon" "$IBL" integrate c.exr --normal 0,1,0 --view 0,-1,0
expect_error 2 "--method" "$IBL" integrate c.exr --method bogus --normal 0,1,0
expect_error 2 "--brdf" "$IBL" integrate c.exr --brdf bogus --normal 0,1,0
expect_error 2 "roughness" "$IBL" integrate c.exr --brdf ggx --roughness 2 --normal 0,1,0
expect_error 2 "--normal" "$IBL" integrate c.exr
expect_error 1 "missing.exr" "$IBL" integrate missing.exr --normal 0,1,0
expect_ok "$IBL" integrate --help
finish
