#!/usr/bin/env bash
# The study (docs/study.md) with GNU parallel: N shards (`sonnplan study
# --shard I/N`) at the same time on this machine, or spread over ssh hosts
# with `SSHLOGIN=host1,host2` (GNU parallel's --sshlogin; the hosts must share
# this directory and binary), then the merge once all of them succeeded.
# Run from the repository root after `cargo build --release`.
#
#   scripts/study-parallel.sh [N] [study options ...]
#
# N shards (default 2); the options go to every shard unchanged. Shard I
# writes $OUT/I/shard.cbor; the merge writes $OUT/merged and docs/study.md.
# OUT defaults to out/study-shards; JOBS (rows per shard at a time) to 1.
set -euo pipefail
n=${1:-2}
shift || true
out=${OUT:-out/study-shards}
bin=./target/release/sonnplan
mkdir -p "$out"
remote=()
if [ -n "${SSHLOGIN:-}" ]; then
    remote=(--sshlogin "$SSHLOGIN" --workdir .)
fi
parallel "${remote[@]}" --jobs "$n" --halt now,fail=1 --joblog "$out/joblog" \
    "$bin" study --shard {}/"$n" --jobs "${JOBS:-1}" --out "$out"/{} "$@" \
    '>' "$out"/{}.log '2>&1' ::: $(seq 1 "$n")
# shellcheck disable=SC2046 # one directory per shard
"$bin" study merge $(seq -f "$out/%g" 1 "$n") --out "$out/merged" --docs docs
