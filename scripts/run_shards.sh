#!/usr/bin/env bash
# run_shards.sh N CMD...: runs a GoogleTest binary as N shards in parallel
# (GTEST_TOTAL_SHARDS / GTEST_SHARD_INDEX: each test runs in exactly one
# shard), prints each shard's output in order, and fails when any shard
# fails. `make test-asan` uses it so the sanitizer pass uses both cores.
set -u
n=${1:-}
[[ $n =~ ^[1-9][0-9]*$ ]] || { echo "run_shards.sh: the shard count must be a positive integer, not '$n'" >&2; exit 2; }
shift
dir=$(mktemp -d)
pids=()
trap 'rm -rf "$dir"' EXIT
trap 'kill "${pids[@]}" 2>/dev/null; exit 130' INT TERM
for ((i = 0; i < n; i++)); do
    GTEST_TOTAL_SHARDS=$n GTEST_SHARD_INDEX=$i "$@" >"$dir/$i.log" 2>&1 &
    pids+=($!)
done
rc=0
for ((i = 0; i < n; i++)); do
    wait "${pids[$i]}" || rc=1
    echo "== shard $((i + 1)) of $n"
    cat "$dir/$i.log"
done
exit $rc
