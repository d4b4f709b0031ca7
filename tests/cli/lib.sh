# Helpers for the CLI tests. Source from a test script run as
#   bash script.sh /path/to/ibl /path/to/scratchdir
# Sets IBL (the binary), TMP (a fresh scratch folder), WORK (where commands
# write) and LOG (captured output). Every check prints what it checks; the
# first failure prints why and exits 1.
set -u

[ $# -ge 2 ] || { echo "usage: bash $0 /path/to/ibl /path/to/scratchdir" >&2; exit 2; }
IBL=$(realpath "$1")
TMP=$2
[ -x "$IBL" ] || { echo "FAIL: $IBL is not an executable" >&2; exit 1; }
rm -rf "$TMP"
mkdir -p "$TMP/work" "$TMP/log"
TMP=$(realpath "$TMP")
WORK=$TMP/work
LOG=$TMP/log
cd "$WORK" || exit 1
TIMEOUT=${IBL_TEST_TIMEOUT:-60}
NCHECKS=0

step() { echo "-- $*"; }
die() {
    echo "FAIL: $*" >&2
    for f in "$LOG/stdout" "$LOG/stderr"; do
        [ -s "$f" ] && { echo "   $(basename "$f"):" >&2; sed -n '1,20s/^/     /p' "$f" >&2; }
    done
    exit 1
}
ok() { NCHECKS=$((NCHECKS + 1)); echo "   ok: $*"; }
finish() { echo "PASS: $(basename "$0" .sh): $NCHECKS checks"; exit 0; }

# run CMD...: runs with a timeout, stdout/stderr to $LOG; sets RC.
run() {
    timeout "$TIMEOUT" "$@" >"$LOG/stdout" 2>"$LOG/stderr"
    RC=$?
    [ $RC -ne 124 ] || die "timed out after ${TIMEOUT}s: $*"
    [ $RC -lt 128 ] || die "crashed (exit $RC, signal $((RC - 128))): $*"
}

# expect_ok CMD...: exit 0.
expect_ok() {
    run "$@"
    [ $RC -eq 0 ] || die "exit $RC (expected 0): $*"
    ok "$*"
}

# A listing with checksums of everything under a folder (temp files included).
snapshot() {
    (cd "$1" && find . -mindepth 1 -printf '%y %p\n' | sort && find . -type f -exec sha256sum {} + | sort)
}

# expect_error CODE TEXT CMD...: exit CODE, exactly one line on stderr,
# "ibl SUB: ..." containing TEXT, and nothing created, changed or left
# behind in $WORK.
expect_error() {
    local code=$1 text=$2
    shift 2
    local before after nlines
    before=$(snapshot "$WORK")
    run "$@"
    after=$(snapshot "$WORK")
    [ $RC -eq "$code" ] || die "exit $RC (expected $code): $*"
    nlines=$(wc -l <"$LOG/stderr")
    [ "$nlines" -eq 1 ] || die "stderr has $nlines lines (expected 1): $*"
    grep -q '^ibl[a-z ]*: ' "$LOG/stderr" || die "stderr does not start with 'ibl SUB: ': $*"
    grep -qF -- "$text" "$LOG/stderr" || die "stderr does not mention '$text': $*"
    [ "$before" = "$after" ] || die "the folder changed: $(diff <(echo "$before") <(echo "$after") | head -5 | tr '\n' ' ')"
    ok "exit $code, '$(tr -d '\n' <"$LOG/stderr")'"
}

# expect_file PATH: exists and is not empty.
expect_file() { [ -s "$1" ] || die "missing or empty output $1"; }

# JSON from `ibl info --json` (one line, fixed keys); no jq needed.
# json_array FILE KEY -> "a b c"; json_number FILE KEY -> "x".
json_array() { grep -o "\"$2\":\[[^]]*\]" "$1" | head -n1 | sed 's/.*\[//; s/\]//; s/,/ /g'; }
json_number() { grep -o "\"$2\":[-+0-9.eE]*" "$1" | head -n1 | sed 's/.*://'; }

# info_json FILE [ARGS...] -> writes $LOG/FILE-basename.json, prints its path.
info_json() {
    local f=$1
    shift
    local out="$LOG/$(basename "$f" | tr '%' '_').json"
    timeout "$TIMEOUT" "$IBL" info "$f" --json "$@" >"$out" 2>"$LOG/stderr" || die "ibl info $f --json $* failed"
    echo "$out"
}

# near A B RELTOL [ABSTOL]: |a - b| <= reltol * max(|a|, |b|) + abstol.
near() {
    awk -v a="$1" -v b="$2" -v r="$3" -v t="${4:-0}" 'BEGIN {
        num = "^[-+]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][-+]?[0-9]+)?$";
        if (a !~ num || b !~ num) exit 1;
        d = a - b; if (d < 0) d = -d; m = a < 0 ? -a : a; n = b < 0 ? -b : b; if (n > m) m = n;
        exit !(d <= r * m + t) }'
}

# expect_integral FILE "r g b" RELTOL [INFO ARGS...]: the per-channel sphere
# integral from `ibl info --json` matches.
expect_integral() {
    local f=$1 want=$2 tol=$3
    shift 3
    local j got
    j=$(info_json "$f" "$@")
    got=$(json_array "$j" integral)
    [ -n "$got" ] || die "no integral in ibl info --json $f"
    read -r g0 g1 g2 <<<"$got"
    read -r w0 w1 w2 <<<"$want"
    near "$g0" "$w0" "$tol" 1e-9 && near "$g1" "$w1" "$tol" 1e-9 && near "$g2" "$w2" "$tol" 1e-9 ||
        die "integral of $f is ($got), expected ($want) within $tol"
    ok "integral of $(basename "$f") = ($got) ~ ($want)"
}

# expect_same_integral A B RELTOL [INFO ARGS FOR B...]
expect_same_integral() {
    local a=$1 b=$2 tol=$3
    shift 3
    local ia
    ia=$(json_array "$(info_json "$a")" integral)
    [ -n "$ia" ] || die "no integral in ibl info --json $a"
    expect_integral "$b" "$ia" "$tol" "$@"
}

# expect_similar A B FAIL [PERCENT HARDFAIL]: oiiotool --diff; every pixel
# within FAIL, or (with PERCENT) all but PERCENT % of the pixels within FAIL
# and every pixel within HARDFAIL.
expect_similar() {
    [ -s "$1" ] && [ -s "$2" ] || die "missing image to compare: $1 $2"
    local extra=()
    [ $# -ge 4 ] && extra=(--failpercent "$4" --hardfail "$5")
    timeout "$TIMEOUT" oiiotool "$1" "$2" --fail "$3" "${extra[@]}" --diff >"$LOG/stdout" 2>"$LOG/stderr" ||
        die "$1 and $2 differ by more than $3 ${4:+($4% allowed, hard limit $5)}: $(grep -E 'Mean error|Max error|over' "$LOG/stdout" | tr '\n' ' ')"
    ok "$(basename "$1") ~ $(basename "$2") ($(grep -E 'Max error' "$LOG/stdout" | sed 's/^ *//; s/values are.*//'))"
}

# Small inputs made with oiiotool only (independent of ibl synth).
make_constant() { oiiotool --pattern constant:color="$3" "$2" 3 -d float -o "$1" || die "oiiotool could not make $1"; }

# Run directly (CTest runs every tests/cli/*.sh), this file checks its own
# helpers, so a broken helper cannot make the other tests pass vacuously.
if [ "${BASH_SOURCE[0]}" = "$0" ]; then
    step "lib.sh helpers"
    near 1 1.0000001 1e-6 || die "near 1 1.0000001 1e-6"
    ! near 1 1.1 1e-3 || die "near 1 1.1 1e-3 should fail"
    ! near nan 1 1 || die "near nan 1 1 should fail"
    ! near 1 "" 1 || die "near with an empty value should fail"
    ok "near"
    echo '{"a":[1,2.5e-3,-3],"n":-1.5e-3,"m":{"x":1}}' >j.json
    [ "$(json_array j.json a)" = "1 2.5e-3 -3" ] || die "json_array: '$(json_array j.json a)'"
    [ "$(json_number j.json n)" = "-1.5e-3" ] || die "json_number: '$(json_number j.json n)'"
    ok "json_array, json_number"
    make_constant a.exr 8x4 1
    expect_similar a.exr a.exr 1e-6
    make_constant b.exr 8x4 2
    ( expect_similar a.exr b.exr 0.5 ) >/dev/null 2>&1 && die "expect_similar passed on different images"
    ok "expect_similar fails on different images"
    ( expect_file missing.exr ) >/dev/null 2>&1 && die "expect_file passed on a missing file"
    ok "expect_file fails on a missing file"
    finish
fi
