#!/usr/bin/env bash
# The study (docs/study.md) as a Slurm job array: one array task per shard
# (`sonnplan study --shard I/N`), and a merge job that Slurm starts only when
# every task has succeeded (`--dependency=afterok`). Run it from the repository
# root on the cluster's login node after `cargo build --release`; every task
# must run this same binary (the merge refuses shards of another build).
#
#   scripts/study-slurm.sh [N] [study options ...]
#
# N shards (default 8); the options go to every shard unchanged (e.g.
# `--data-style both --seeds 3`). Shard I writes $OUT/I/shard.cbor and its
# checkpoints; the merge writes $OUT/merged and docs/study.md.
# OUT defaults to out/study-shards; CPUS (per task, default 2) is passed to
# Slurm and to the shard's --jobs.
set -euo pipefail
n=${1:-8}
shift || true
out=${OUT:-out/study-shards}
cpus=${CPUS:-2}
bin=./target/release/sonnplan
mkdir -p "$out"
opts=$(printf ' %q' "$@")
array=$(sbatch --parsable --job-name=sonnplan-study --array=1-"$n" \
    --cpus-per-task="$cpus" --output="$out/shard-%a.log" \
    --wrap="$bin study --shard \${SLURM_ARRAY_TASK_ID}/$n --jobs $cpus --out $out/\${SLURM_ARRAY_TASK_ID}$opts")
dirs=$(seq -f "$out/%g" 1 "$n" | tr '\n' ' ')
sbatch --job-name=sonnplan-study-merge --dependency=afterok:"$array" \
    --output="$out/merge.log" \
    --wrap="$bin study merge $dirs --out $out/merged --docs docs"
echo "submitted array job $array ($n shards) and its merge; logs in $out/"
