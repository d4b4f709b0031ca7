# ibl sh: white furnace and a linear probe through the command line, the
# export forms, and usage errors.
source "$(dirname "$0")/lib.sh"

step "white furnace: a constant 0.5 latlong gives L00 = sqrt(4 pi) 0.5, other bands ~0"
# Y00 is constant, so L00 is exact; the other bands are the midpoint rule of
# Y_lm over each 256x128 texel: O(h^2) ~ 1e-4 of L00.
expect_ok "$IBL" synth constant c.exr --value 0.5 --size 256 --quiet
expect_ok "$IBL" sh c.exr --order 2 --json
l00=$(grep -o '"coefficients":\[\[[-+0-9.eE]*' "$LOG/stdout" | sed 's/.*\[\[//')
near "$l00" "$(awk 'BEGIN{printf "%.17g", sqrt(4*atan2(0,-1))*0.5}')" 1e-12 || die "L00 = $l00"
ok "L00 = $l00"
others=$(grep -o '\],\[[-+0-9.eE]*' "$LOG/stdout" | sed 's/.*\[//' | awk '{ if ($1 < 0) $1 = -$1; if ($1 > m) m = $1 } END { print m + 0 }')
near "$others" 0 0 2e-4 || die "largest other coefficient $others"
ok "largest other coefficient $others"

step "irradiance of a linear probe: E(+Y) = pi a + (2 pi / 3) b at order 1"
expect_ok "$IBL" synth linear lin.exr --value 1 --gradient 0.5 --direction 0,1,0 --size 512 --quiet
expect_ok "$IBL" sh lin.exr --order 1 --irradiance --json
# E(n) = sum_k c_k Y_k(n); at n = +Y only Y00 and Y1-1 are non-zero
read -r c0 c1 < <(grep -o '\[[-+0-9.eE]*,' "$LOG/stdout" | head -2 | tr -d '[,' | tr '\n' ' ')
e=$(awk -v a="$c0" -v b="$c1" 'BEGIN { printf "%.12g", a * 0.282094791773878 + b * 0.48860251190292 }')
want=$(awk 'BEGIN { pi = atan2(0, -1); printf "%.12g", pi * 1 + 2 * pi / 3 * 0.5 }')
near "$e" "$want" 1e-4 || die "E(+Y) = $e, want $want"
ok "E(+Y) = $e (closed form $want)"

step "export forms"
expect_ok "$IBL" sh c.exr --format threejs --json
grep -q '"sh"' "$LOG/stdout" || die "three.js export has no sh array"
ok "three.js LightProbe JSON"
expect_ok "$IBL" sh c.exr --format shader --json
ok "shader form"
expect_ok "$IBL" sh --help

step "engine forms of the constant 0.5 probe: E / pi = 0.5 in the constant term"
# E = pi L for a constant L: Filament's f0 and Unity's SHA.w are E / pi = 0.5
# (to the projection's 1e-4 on the non-constant bands, which feed f0 only
# through f6's -1 for Filament: 0.5 exactly up to that).
expect_ok "$IBL" sh c.exr --format filament --json
f0=$(grep -o '"coefficients":\[\[[-+0-9.eE]*' "$LOG/stdout" | sed 's/.*\[\[//')
near "$f0" 0.5 1e-3 || die "Filament f0 = $f0"
ok "Filament f0 = $f0"
expect_ok "$IBL" sh c.exr --format unity --json
shaw=$(json_array "$LOG/stdout" unity_SHAr | awk '{ print $4 }')
near "$shaw" 0.5 1e-3 || die "unity_SHAr.w = $shaw"
near "$(json_array "$LOG/stdout" unity_SHC | awk '{ print $4 }')" 1 0 || die "unity_SHC.w is not 1"
ok "unity_SHAr.w = $shaw, unity_SHC.w = 1"
expect_ok "$IBL" sh c.exr --format three --json
grep -q '"sh"' "$LOG/stdout" || die "--format three is not the three.js export"
ok "--format three is the three.js export"
expect_ok "$IBL" sh c.exr --format unity
grep -q "unity_SHBb" "$LOG/stdout" || die "the Unity table has no unity_SHBb row"
ok "Unity table"
expect_ok "$IBL" sh c.exr --format gltf
grep -q "irradianceCoefficients" "$LOG/stdout" || die "the glTF table does not name irradianceCoefficients"
ok "glTF table (tests/cli/bake.sh checks its numbers)"

step "usage errors"
expect_error 2 "window" "$IBL" sh c.exr --window bogus
expect_error 2 "order" "$IBL" sh c.exr --order 99
expect_error 2 "irradiance" "$IBL" sh c.exr --format unity --irradiance
expect_error 2 "irradiance" "$IBL" sh c.exr --format filament --irradiance
expect_error 2 "unknown form" "$IBL" sh c.exr --format babylon
expect_error 1 "missing.exr" "$IBL" sh missing.exr
finish
