#!/usr/bin/env bash
# The service's worst case read against the machine's own (docs/service.md,
# "Real-time deployment"). For each CPU hog setting (none, then stress-ng on
# the client's CPU) and each wait mode (busy, event): serve the graph pinned
# to --cpu with locked memory at SCHED_FIFO, run `sonnplan bench --requests N`
# from the other CPU, and run cyclictest on the serving CPU at the same time
# (a higher priority than the server, so it measures what the machine does to
# a sleeping real-time thread there, and the server is read against it).
#
# A developer tool, not CI: it installs stress-ng and rt-tests from Debian
# (apt-get) when they are missing, unless --no-install.
#
#   scripts/worst-case.sh [--requests N] [--cpu C] [--client-cpu C]
#       [--graph G.sonn] [--data CSV] [--modes "busy event"] [--hogs "none cpu"]
#       [--out DIR] [--no-install]
#
# Prints one line per run and writes DIR/<mode>-<hog>.json (the bench report),
# DIR/<mode>-<hog>.cyclictest and DIR/summary.txt.
set -euo pipefail

REQUESTS=1000000
CPU=1
CLIENT_CPU=0
PRIO=80
CYCLIC_PRIO=90
GRAPH=out/demo/graph.sonn
DATA=out/demo/data.csv
MODES="busy event"
HOGS="none cpu"
OUT=target/worst-case
INSTALL=1
while [ $# -gt 0 ]; do
  case "$1" in
    --requests) REQUESTS=$2; shift 2 ;;
    --cpu) CPU=$2; shift 2 ;;
    --client-cpu) CLIENT_CPU=$2; shift 2 ;;
    --graph) GRAPH=$2; shift 2 ;;
    --data) DATA=$2; shift 2 ;;
    --modes) MODES=$2; shift 2 ;;
    --hogs) HOGS=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --no-install) INSTALL=0; shift ;;
    -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
    *) echo "worst-case.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
B=${SONNPLAN:-target/release/sonnplan}
[ -x "$B" ] || { echo "worst-case.sh: no $B; run \`cargo build --release\` or set SONNPLAN" >&2; exit 2; }
[ -f "$GRAPH" ] || { echo "worst-case.sh: no graph $GRAPH; run \`sonnplan demo\` (writes out/demo/graph.sonn and data.csv) or pass --graph" >&2; exit 2; }
have() { command -v "$1" >/dev/null 2>&1; }
if { ! have cyclictest || ! have stress-ng; } && [ "$INSTALL" = 1 ]; then
  apt-get install -y --no-install-recommends rt-tests stress-ng
fi
have cyclictest || echo "note: cyclictest (rt-tests) missing: no machine figure"
have stress-ng || echo "note: stress-ng missing: runs with a hog run without one"

# Real-time scheduling needs root (or CAP_SYS_NICE); without it the runs are
# pinned and locked only, and say so.
RT=(--rt-priority "$PRIO"); CHRT=(chrt -f "$PRIO")
if [ "$(id -u)" != 0 ]; then RT=(); CHRT=(); echo "note: not root: no SCHED_FIFO"; fi
DATA_ARGS=(); [ -n "$DATA" ] && [ -f "$DATA" ] && DATA_ARGS=(--data "$DATA")

mkdir -p "$OUT"
: > "$OUT/summary.txt"
say() { echo "$*" | tee -a "$OUT/summary.txt"; }
say "machine: $(nproc) CPUs, $(lscpu | sed -n 's/^Model name: *//p'), kernel $(uname -r); serving CPU $CPU, client CPU $CLIENT_CPU; $REQUESTS requests per run"

kids=()
cleanup() { for p in "${kids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
trap 'exit 130' INT TERM

for hog in $HOGS; do
  for mode in $MODES; do
    tag="$mode-$hog"
    P="worst-case-$$-$tag/"
    "$B" serve --graph "$GRAPH" --prefix "$P" --mode "$mode" --cpu "$CPU" --mlock "${RT[@]}" 2> "$OUT/$tag.serve.log" &
    SP=$!; kids+=("$SP")
    for _ in $(seq 200); do "$B" status --prefix "$P" >/dev/null 2>&1 && break; sleep 0.1; done
    HP=""
    if [ "$hog" = cpu ] && have stress-ng; then
      stress-ng --cpu 1 --taskset "$CLIENT_CPU" --timeout 3600 --quiet & HP=$!; kids+=("$HP")
    fi
    CP=""
    if have cyclictest; then
      cyclictest -q -m -p "$CYCLIC_PRIO" -a "$CPU" -t 1 -i 1000 > "$OUT/$tag.cyclictest" 2>&1 & CP=$!; kids+=("$CP")
    fi
    case "$mode" in busy) W=(--wait spin --no-notify) ;; *) W=(--wait event) ;; esac
    load=$(cut -d' ' -f1-3 /proc/loadavg)
    ok=0
    taskset -c "$CLIENT_CPU" "${CHRT[@]}" "$B" bench --prefix "$P" --graph "$GRAPH" "${DATA_ARGS[@]}" \
      --requests "$REQUESTS" --deadline-us 100000 "${W[@]}" --json > "$OUT/$tag.json" || ok=$?
    [ -n "$CP" ] && { kill -TERM "$CP"; wait "$CP" || true; }
    [ -n "$HP" ] && { kill "$HP"; wait "$HP" 2>/dev/null || true; }
    kill "$SP"; wait "$SP" 2>/dev/null || true
    cmax=""
    if [ -n "$CP" ]; then cmax=$(sed -n 's/.*Max: *\([0-9]*\).*/\1/p' "$OUT/$tag.cyclictest" | tail -1); fi
    rt=$(python3 -c 'import json,sys; r=json.load(open(sys.argv[1]))["round_trip_us"]; print("p50 %.1f  p99 %.1f  p99.9 %.1f  p99.99 %.1f  max %.1f" % (r["p50"], r["p99"], r["p999"], r["p9999"], r["max"]))' "$OUT/$tag.json")
    say "$mode, hog $hog (load $load, bench exit $ok): round trip $rt µs; cyclictest max ${cmax:-n/a} µs"
  done
done
