#!/usr/bin/env bash
# How the service's cost grows with the graph (docs/service.md, "Scaling"):
# trains the demo data with the GNG 9.4 preset changed only in `lambda` and
# `runs` (one graph per size), exports each (`--reduce`), serves it in busy
# mode and sends the cross-barrier pairs of the data (`bench --data`: the
# first sample of one trajectory to the last of the next), then prints one
# table row per size.
#
#   scripts/scaling.sh [--quick] [--sizes "LAMBDA:RUNS ..."] [--trajectories N]
#       [--requests N] [--out DIR] [--bin PATH]
#
# Defaults: sizes "20:4 5:4 5:8" (≈ 10k, 40k, 81k neurons on the 1,230 demo
# trajectories), 10,000 requests per size, out target/scaling, the release
# binary target/release/sonnplan (build it first). `--quick` (what CI runs):
# 40 trajectories, sizes "20:1 5:2", 300 requests.
#
# Columns: neurons, edges, file bytes, export wall ms (of it: hub labels),
# server compute p50 / p99 µs (busy mode, the client spinning), waypoints
# p50 / p99 of the OK answers, NO_PATH answers. Each size's bench report is
# DIR/<lambda>-<runs>.json, the table DIR/table.md.
set -euo pipefail
cd "$(dirname "$0")/.."

SIZES="20:4 5:4 5:8"
TRAJ=""
REQUESTS=10000
OUT=target/scaling
BIN=target/release/sonnplan
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) SIZES="20:1 5:2"; TRAJ=40; REQUESTS=300; shift ;;
    --sizes) SIZES=$2; shift 2 ;;
    --trajectories) TRAJ=$2; shift 2 ;;
    --requests) REQUESTS=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --bin) BIN=$2; shift 2 ;;
    *) echo "scaling.sh: unknown argument $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
[ -x "$BIN" ] || { echo "scaling.sh: no binary at $BIN: run \`cargo build --release\` or pass --bin" >&2; exit 2; }
mkdir -p "$OUT"
SERVER=""
trap '[ -n "$SERVER" ] && kill "$SERVER" 2>/dev/null; true' EXIT

DATA=$OUT/data.csv
"$BIN" generate --out "$DATA" ${TRAJ:+--trajectories "$TRAJ"} >/dev/null
TABLE=$OUT/table.md
{
  echo "| lambda, runs | neurons | edges | file bytes | export ms (labels) | compute p50 µs | p99 µs | waypoints p50 (p99) | NO_PATH |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
} >"$TABLE"
for size in $SIZES; do
  lambda=${size%%:*}
  runs=${size##*:}
  tag=$lambda-$runs
  preset=$OUT/gng-$tag.toml
  sed -e "s/^lambda = .*/lambda = $lambda/" -e "s/^runs = .*/runs = $runs/" \
    configs/presets/gng-9.4.toml >"$preset"
  "$BIN" train --model gng --preset "$preset" --data "$DATA" --out "$OUT/$tag.ckpt" --quiet >"$OUT/$tag.train.log" 2>&1
  line=$("$BIN" export --model-file "$OUT/$tag.ckpt" --out "$OUT/$tag.sonn" --reduce | grep '^wrote ')
  # "wrote P (B bytes, mode M): KIND N neurons, E edges, ... in X ms (labels Y ms)"
  neurons=$(sed -E 's/.* ([0-9]+) neurons.*/\1/' <<<"$line")
  edges=$(sed -E 's/.* ([0-9]+) edges.*/\1/' <<<"$line")
  export_ms=$(sed -E 's/.* in ([0-9.]+) ms \(labels.*/\1/' <<<"$line")
  labels_ms=$(sed -E 's/.*\(labels ([0-9.]+) ms\).*/\1/' <<<"$line")
  bytes=$(stat -c %s "$OUT/$tag.sonn")

  prefix=scaling-$$-$tag/
  RUST_LOG=warn "$BIN" serve --graph "$OUT/$tag.sonn" --prefix "$prefix" --mode busy >"$OUT/$tag.serve.log" 2>&1 &
  SERVER=$!
  "$BIN" status --prefix "$prefix" --timeout-ms 60000 >/dev/null
  "$BIN" bench --prefix "$prefix" --data "$DATA" --requests "$REQUESTS" --wait spin --no-notify \
    --deadline-us 100000 --json >"$OUT/$tag.json"
  kill "$SERVER"
  wait "$SERVER" 2>/dev/null || true
  SERVER=""

  j=$OUT/$tag.json
  errors=$(jq .errors "$j")
  [ "$errors" = 0 ] || { echo "scaling.sh: $errors requests without an answer at $tag (see $j)" >&2; exit 1; }
  row=$(jq -r --arg size "$lambda, $runs" --arg n "$neurons" --arg e "$edges" --arg b "$bytes" \
    --arg x "$export_ms" --arg l "$labels_ms" \
    '"| \($size) | \($n) | \($e) | \($b) | \($x) (\($l)) | \(.server_compute_us.p50) | \(.server_compute_us.p99) | \(.waypoints.p50) (\(.waypoints.p99)) | \(.statuses.NO_PATH // 0) |"' "$j")
  echo "$row" >>"$TABLE"
  echo "$row"
done
echo "table: $TABLE ($(nproc) CPUs, load $(cut -d' ' -f1-3 /proc/loadavg))"
