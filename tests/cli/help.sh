# --help and --version: every subcommand documents itself and exits 0;
# `ibl --help` lists the subcommands with one line each.
source "$(dirname "$0")/lib.sh"

SUBCOMMANDS="convert info synth"

step "ibl --help lists every subcommand"
expect_ok "$IBL" --help
for s in $SUBCOMMANDS; do
    grep -qE "^ +$s +[A-Za-z]" "$LOG/stdout" || die "ibl --help does not list '$s' with a summary"
done
ok "lists $SUBCOMMANDS"

step "ibl --version"
expect_ok "$IBL" --version
grep -qE '^ibl [0-9]+\.[0-9]+' "$LOG/stdout" || die "unexpected --version output"
ok "$(cat "$LOG/stdout")"

step "every subcommand has --help"
for s in $SUBCOMMANDS; do
    expect_ok "$IBL" "$s" --help
    grep -q -- "--" "$LOG/stdout" || die "ibl $s --help shows no options"
    [ ! -s "$LOG/stderr" ] || die "ibl $s --help wrote to stderr"
done
expect_ok "$IBL" convert --help
for opt in --to --from --size --rotate --mirror --convention --to-convention --sun-to --sun-from --format --bad-pixels --colorspace --exposure --quiet; do
    grep -q -- "$opt" "$LOG/stdout" || die "ibl convert --help does not mention $opt"
done
ok "convert --help names all its options"
expect_ok "$IBL" synth --help
for opt in --to --size --value --gradient --direction --half-angle --radiance --sky --cells --sh --format --to-convention --exposure; do
    grep -q -- "$opt" "$LOG/stdout" || die "ibl synth --help does not mention $opt"
done
ok "synth --help names all its options"

finish
