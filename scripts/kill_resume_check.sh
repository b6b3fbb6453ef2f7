#!/bin/sh
# Kill-safety check of the result store (opt-in, about three times a quick study):
#
#   scripts/kill_resume_check.sh [WORK]
#
# Runs `convergence --quick` once uninterrupted (WORK/plain, reused if already there), then
# again in WORK/killed, killed with SIGKILL twice at random moments and restarted each time
# with the same command. Checks that each restart reuses at least the records on disk when it
# was killed and says so, and that the final convergence.csv equals the uninterrupted one in
# every column but wall_seconds (so every error column, bit for bit).
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
W=${1:-$(mktemp -d /tmp/sphbench-kill.XXXXXX)}
B=$ROOT/target/release/sphbench
log() { printf '%s kill_resume: %s\n' "$(date +%T)" "$*"; }
cd "$ROOT"
cargo build --release --quiet
[ -s "$W/plain/convergence.csv" ] || "$B" convergence --quick --out "$W/plain" > "$W/plain.log"
rm -rf "$W/killed"
for round in 1 2; do
    "$B" convergence --quick --out "$W/killed" > "$W/start$round.log" 2>&1 &
    pid=$!
    wait_s=$(awk -v s="$(od -An -N2 -tu2 /dev/urandom)" 'BEGIN { srand(s); print int(15 + 45 * rand()) }')
    sleep "$wait_s"
    kill -9 "$pid" 2>/dev/null || { log "round $round: the study ended before the kill"; exit 1; }
    wait "$pid" 2>/dev/null || true
    held=$(find "$W/killed/store" -name '*.json' 2>/dev/null | wc -l)
    log "round $round: SIGKILL after ${wait_s} s; $held records on disk"
    eval "held$round=$held"
done
"$B" convergence --quick --out "$W/killed" > "$W/start3.log"
# Each start says what it reused; a restart must reuse every record the kill left.
for round in 2 3; do
    reused=$(sed -n 's/.*; \([0-9]*\) reused from .*/\1/p' "$W/start$round.log" | head -1)
    prev=$(eval echo "\$held$((round - 1))")
    log "start $round: '$(grep -m1 'reused from' "$W/start$round.log")'"
    [ "$reused" -ge "$prev" ] || { log "start $round reused $reused < $prev records on disk"; exit 1; }
done
python3 "$ROOT/scripts/same_csv.py" "$W/killed/convergence.csv" "$W/plain/convergence.csv" "killed twice and resumed == uninterrupted"
log "ok: outputs in $W"
