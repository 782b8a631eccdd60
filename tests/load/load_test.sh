#!/usr/bin/env bash
# Network load test on this machine: throng-server on a scene (default: plaza_10k, 10,000
# agents) and throng-bots with many spectators and a few players, both on loopback, sharing
# the same cores. Prints the bots' JSON report and the server's last status line.
#
#   tests/load/load_test.sh [--build DIR] [--scene FILE] [--spectators N] [--players M]
#                           [--seconds S] [--verify-fraction F] [--server-threads T]
#                           [--ramp-seconds R] [--warmup W]
#
# Figures from this script go in docs/performance.md ("Network").
set -euo pipefail
cd "$(dirname "$0")/../.."

build=build/release
scene=content/scenes/plaza_10k.json
spectators=1000
players=20
seconds=30
verify=0.003  # 10k-agent decodes cost ~1.5 ms each: a few verifying clients, the rest header-only
threads=1
warmup=5
ramp=5  # s over which the bots connect: 1,000 first full snapshots at once are a flood
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --scene) scene=$2; shift 2 ;;
    --spectators) spectators=$2; shift 2 ;;
    --players) players=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --verify-fraction) verify=$2; shift 2 ;;
    --server-threads) threads=$2; shift 2 ;;
    --warmup) warmup=$2; shift 2 ;;
    --ramp-seconds) ramp=$2; shift 2 ;;
    *) echo "load_test.sh: unknown option $1" >&2; exit 2 ;;
  esac
done

server_exe=$build/server/app/throng-server
bots_exe=$build/client/bots/throng-bots
for exe in "$server_exe" "$bots_exe"; do
  [ -x "$exe" ] || { echo "load_test.sh: $exe not built (cmake --build --preset release)" >&2; exit 2; }
done

log=$(mktemp)
trap 'kill "$server_pid" 2>/dev/null || true; rm -f "$log"' EXIT
# The server outlives the bots by a margin and stops by itself in any case.
"$server_exe" --scene "$scene" --port 0 --threads "$threads" \
  --seconds $((warmup + seconds + 30)) --max-clients $((spectators + players + 16)) 2>"$log" &
server_pid=$!

port=""
for _ in $(seq 1 300); do
  port=$(sed -n 's/.*listening on [0-9.]*:\([0-9]*\).*/\1/p' "$log" | head -1)
  [ -n "$port" ] && break
  kill -0 "$server_pid" 2>/dev/null || { cat "$log" >&2; exit 1; }
  sleep 0.1
done
[ -n "$port" ] || { echo "load_test.sh: server did not report its port" >&2; cat "$log" >&2; exit 1; }
sleep "$warmup"  # let the crowd start walking

"$bots_exe" --server "127.0.0.1:$port" --spectators "$spectators" --players "$players" \
  --seconds "$seconds" --ramp-seconds "$ramp" --verify-fraction "$verify" --json
echo "--- server's last status line:" >&2
grep -v summary "$log" | tail -1 >&2
