# ibl writes (issue 16, "Writes"): only regular files are replaced (devices,
# FIFOs and sockets refused before any work; a symbolic link is followed to
# the regular file it names), write errors past a file size limit fail and
# keep the old file, stdout errors fail, signals during a write remove the
# temporaries, a later run removes stale temporaries of dead writers, and
# empty names and bad %-patterns are usage errors found before any work.
# Needs no privileges; the device case uses mknod and is skipped (saying so)
# where that is not allowed.
source "$(dirname "$0")/lib.sh"

# no_temps: no temporary file (".NAME.tmp.*") anywhere under $WORK.
no_temps() {
    local t
    t=$(find "$WORK" -name '.*.tmp.*' | head -n3 | tr '\n' ' ')
    [ -z "$t" ] || die "temporaries left behind: $t"
}

# "${LIMITED[@]}" SIZE_KB CMD...: runs CMD with the file size limit SIZE_KB
# and SIGXFSZ ignored (a write past the limit then fails with EFBIG, as on a
# full disk). An array, not a function: run and expect_error use timeout.
LIMITED=(bash -c 'trap "" XFSZ; ulimit -f "$0"; exec "$@"')

# expect_full CMD...: stdout on /dev/full gives exit 1 and one line on
# stderr about standard output.
expect_full() {
    timeout "$TIMEOUT" "$@" >/dev/full 2>"$LOG/stderr"
    RC=$?
    [ $RC -eq 1 ] || die "exit $RC (expected 1) with stdout on /dev/full: $*"
    [ "$(wc -l <"$LOG/stderr")" -eq 1 ] || die "stderr has $(wc -l <"$LOG/stderr") lines (expected 1): $*"
    grep -q "^ibl[a-z ]*: cannot write to standard output" "$LOG/stderr" || die "no stdout error: $*"
    ok "> /dev/full: '$(cat "$LOG/stderr")'"
}

step "inputs"
make_constant c.exr 32x16 0.5
oiiotool --pattern noise:type=uniform:min=0:max=1 512x256 3 -d float -o noise.exr >/dev/null ||
    die "oiiotool could not make noise.exr"
printf 'nx,ny,nz,vx,vy,vz\n0,1,0,0,1,0\n' >q1.csv

step "a device, FIFO or socket at the output is refused before any work and left as it is"
if mknod dev.exr c 1 3 2>/dev/null; then  # a second /dev/null, inside the scratch folder
    expect_error 1 "dev.exr: is a character device, not a regular file" "$IBL" convert c.exr dev.exr --to latlong
    [ -c dev.exr ] || die "dev.exr is no longer a device"
    ok "the device is still a device"
else
    echo "   skip: mknod not permitted here (the FIFO and socket cases below cover the rule)"
fi
mkfifo fifo.exr
expect_error 1 "fifo.exr: is a FIFO, not a regular file" "$IBL" convert c.exr fifo.exr --to latlong
expect_error 1 "fifo.exr: is a FIFO" "$IBL" convert missing.exr fifo.exr --to latlong  # before the input is read
expect_error 1 "fifo.exr: is a FIFO" "$IBL" synth constant fifo.exr --size 16
expect_error 1 "fifo.exr: is a FIFO" "$IBL" filter c.exr fifo.exr --kernel phong --size 8
[ -p fifo.exr ] || die "fifo.exr is no longer a FIFO"
ok "the FIFO is still a FIFO"
if python3 -c 'import socket, sys; socket.socket(socket.AF_UNIX).bind(sys.argv[1])' sock.exr 2>/dev/null; then
    expect_error 1 "sock.exr: is a socket" "$IBL" synth constant sock.exr --size 16
    [ -S sock.exr ] || die "sock.exr is no longer a socket"
else
    echo "   skip: no python3 to make a socket"
fi
mkfifo g_nz.exr
expect_error 1 "g_nz.exr: is a FIFO" "$IBL" synth constant "g_%s.exr" --to faces --size 8
mkfifo lv_2.exr
expect_error 1 "lv_2.exr: is a FIFO" "$IBL" filter c.exr "lv_%d.exr" --kernel ggx --mips 3 --size 8
rm -f g_nz.exr lv_2.exr

step "a symbolic link is followed: the regular file it names is replaced, the link stays"
expect_ok "$IBL" synth constant target.exr --value 1 --size 16
ln -s target.exr link.exr
expect_ok "$IBL" synth constant link.exr --value 2 --size 16
[ -L link.exr ] && [ "$(readlink link.exr)" = target.exr ] || die "link.exr is no longer the link to target.exr"
[ "$(json_array "$(info_json target.exr)" mean)" = "2.0 2.0 2.0" ] || die "target.exr was not replaced through the link"
mkdir sub
expect_ok "$IBL" synth constant sub/far.exr --value 1 --size 16
ln -s sub/far.exr farlink.exr
expect_ok "$IBL" convert target.exr farlink.exr --to latlong
[ -L farlink.exr ] && [ "$(json_array "$(info_json sub/far.exr)" mean)" = "2.0 2.0 2.0" ] ||
    die "sub/far.exr was not replaced through farlink.exr"
no_temps
ok "target.exr and sub/far.exr replaced through their links"
ln -s fifo.exr fifolink.exr
expect_error 1 "fifolink.exr: is a symbolic link to $WORK/fifo.exr, a FIFO" "$IBL" synth constant fifolink.exr --size 16
ln -s /dev/null devlink.exr
expect_error 1 "devlink.exr: is a symbolic link to /dev/null, a character device" \
    "$IBL" convert c.exr devlink.exr --to latlong
ln -s missing.exr dangling.exr
expect_error 1 "dangling.exr: is a symbolic link to a missing file" "$IBL" synth constant dangling.exr --size 16
ln -s c.exr inlink.exr
expect_error 2 "is the input file" "$IBL" convert c.exr inlink.exr --to latlong

step "a write past the file size limit (SIGXFSZ ignored) fails with exit 1 and keeps the old file"
for ext in png exr hdr; do
    expect_ok "$IBL" convert noise.exr "old.$ext" --to latlong --size 16 --quiet
    # noise of 512x256 is > 300 KB in every format; the limit is 64 KB.
    expect_error 1 "old.$ext: cannot write (File too large)" "${LIMITED[@]}" 64 "$IBL" convert noise.exr "old.$ext" --to latlong --quiet
done
expect_error 1 "cannot write (File too large)" "${LIMITED[@]}" 64 "$IBL" filter noise.exr "m_%d.exr" --kernel ggx --mips 3 --to latlong --size 512 --quiet
expect_error 1 "File too large" "${LIMITED[@]}" 64 "$IBL" filter noise.exr chain.exr --kernel ggx --mips 3 --to latlong --size 512 --quiet
expect_error 1 "cannot write (File too large)" "${LIMITED[@]}" 64 "$IBL" synth checker "f_%s.png" --to faces --size 256 --quiet

step "SIGXFSZ (default action) during a write removes the temporary"
before=$(sha256sum old.png)
timeout "$TIMEOUT" bash -c 'ulimit -f 64; exec "$@"' - "$IBL" convert noise.exr old.png --to latlong --quiet \
    >"$LOG/stdout" 2>"$LOG/stderr"
RC=$?
[ $RC -gt 128 ] && [ "$(kill -l $RC)" = XFSZ ] || die "exit $RC (expected 128 + SIGXFSZ)"
[ "$(sha256sum old.png)" = "$before" ] || die "old.png changed"
no_temps
ok "killed by SIGXFSZ, old.png unchanged, no temporary"

step "SIGINT, SIGTERM and SIGHUP during a write remove the temporary"
set -m  # job control: background jobs get SIGINT (else a non-interactive shell ignores it for them)
for sig in INT TERM HUP; do
    size=2048
    while :; do
        "$IBL" synth checker "slow_$sig.png" --size $size --quiet >"$LOG/stdout" 2>"$LOG/stderr" &
        pid=$!
        # the temporary appears when the PNG writer opens it; the checker is
        # encoded for a while after (zlib)
        for _ in $(seq 1 3000); do
            [ -n "$(find . -maxdepth 1 -name ".slow_$sig.png.tmp.*" -print -quit)" ] && break
            kill -0 $pid 2>/dev/null || break
            sleep 0.01
        done
        kill -s $sig $pid 2>/dev/null
        wait $pid
        RC=$?
        # the write won the race (finished, or renamed into place just before
        # the signal: then the file is whole): try a larger image
        if [ $RC -ne 0 ] && [ ! -e "slow_$sig.png" ]; then break; fi
        if [ -e "slow_$sig.png" ]; then
            timeout "$TIMEOUT" oiiotool "slow_$sig.png" --printstats >/dev/null 2>&1 ||
                die "slow_$sig.png is there after SIG$sig but is not a whole PNG"
            no_temps
        fi
        rm -f "slow_$sig.png"
        [ $size -lt 8192 ] || die "could not signal ibl during a write (it finished first at size $size)"
        size=$((size * 2))
    done
    [ $RC -gt 128 ] && [ "$(kill -l $RC)" = "$sig" ] || die "exit $RC after SIG$sig (expected 128 + SIG$sig)"
    [ ! -e "slow_$sig.png" ] || die "slow_$sig.png was written despite SIG$sig"
    no_temps
    ok "SIG$sig at size $size: no output, no temporary"
done
set +m

step "stale temporaries of the output name are removed when no live process owns them"
dead=$(($(cat /proc/sys/kernel/pid_max) + 1))  # no process has this pid
touch ".s.exr.tmp.$dead.abc123" ".s.exr.tmp.$$.def456" ".s.exr.tmp.ghi789" ".t.exr.tmp.$dead.abc123" \
    ".s.exr.tmp.$dead.locked"
flock ".s.exr.tmp.$dead.locked" sleep 30 &
locker=$!
for _ in $(seq 1 100); do flock -n ".s.exr.tmp.$dead.locked" true || break; sleep 0.05; done
expect_ok "$IBL" synth constant s.exr --size 16
[ ! -e ".s.exr.tmp.$dead.abc123" ] || die "the stale temporary of a dead writer is still there"
[ -e ".s.exr.tmp.$$.def456" ] || die "the temporary of a live process (this shell) was removed"
[ -e ".s.exr.tmp.$dead.locked" ] || die "a temporary locked by a live process was removed"
[ -e ".s.exr.tmp.ghi789" ] || die "a temporary without a pid (no owner known) was removed"
[ -e ".t.exr.tmp.$dead.abc123" ] || die "a temporary of another output name was removed"
kill $locker 2>/dev/null
wait $locker 2>/dev/null
rm -f .s.exr.tmp.* .t.exr.tmp.*
ok "dead writer's temporary removed; live, locked, pid-less and other names kept"

step "stdout write errors: exit 1 and one line"
expect_full "$IBL" info c.exr
expect_full "$IBL" info c.exr --json
expect_full "$IBL" sh c.exr
expect_full "$IBL" sh c.exr --json
expect_full "$IBL" integrate c.exr --normal 0,1,0 --quiet
expect_full "$IBL" integrate c.exr --normal 0,1,0 --json --quiet
expect_full "$IBL" integrate c.exr --queries q1.csv --quiet
expect_full "$IBL" filter c.exr rep.exr --kernel phong --size 8 --report --quiet
expect_full "$IBL" --help
awk 'BEGIN { print "nx,ny,nz,vx,vy,vz"; for (k = 0; k < 3000; ++k) print "0,1,0,0,1,0" }' >q3000.csv
"${LIMITED[@]}" 16 "$IBL" integrate c.exr --queries q3000.csv --quiet --method sh >lo.csv 2>"$LOG/stderr"
RC=$?
[ $RC -eq 1 ] && [ "$(wc -l <"$LOG/stderr")" -eq 1 ] && grep -q "cannot write to standard output (File too large)" "$LOG/stderr" ||
    die "a CSV past the file size limit gave exit $RC: $(cat "$LOG/stderr")"
ok "CSV of 3000 queries into a 16 KB limit: '$(cat "$LOG/stderr")'"

step "empty output names and bad patterns are usage errors, found before the input is read"
expect_error 2 "OUT: the output file name is empty" "$IBL" convert missing.exr "" --to latlong
expect_error 2 "OUT: the output file name is empty" "$IBL" synth constant ""
expect_error 2 "OUT: the output file name is empty" "$IBL" filter missing.exr "" --kernel phong
expect_error 2 "f_%%s.exr: unsupported '%%'" "$IBL" convert missing.exr "f_%%s.exr" --to faces
expect_error 2 "lv_%5d.exr: unsupported '%5'" "$IBL" filter missing.exr "lv_%5d.exr" --kernel ggx --mips 3
expect_error 2 "lv_%05d.exr: unsupported '%0'" "$IBL" filter missing.exr "lv_%05d.exr" --kernel ggx --mips 3
expect_error 2 "a_%x.exr: unsupported '%x'" "$IBL" synth constant "a_%x.exr"
expect_error 2 "unsupported '%'" "$IBL" synth constant "a_%" --format exr
expect_error 2 "applies only to a faces output" "$IBL" convert missing.exr "x_%s.exr" --to latlong
expect_error 2 "applies only to a mip chain" "$IBL" convert missing.exr "x_%d.exr" --to latlong
expect_error 2 "applies only to a mip chain" "$IBL" filter missing.exr "x_%d.exr" --kernel phong

no_temps
finish
