#!/usr/bin/env bash
# The main job on its built-in default: builds Release and runs the server on the default
# scene (content/scenes/plaza.json: 2,000 virtual agents in groups, and the scene's synthetic
# overhead camera with 12 people walking, the lights switched off at 9 s and on at 12 s) in
# real time, headless, printing a status line every second. The vision stage runs on its own
# thread; the people it tracks enter the crowd as leaders with virtual teammates, and become
# ghosts the simulation carries on while the camera loses them. A few load-test bots connect
# as spectators and players (the render client replaces them in the next step), and the run
# ends with a summary of the server and of the clients. No real camera or display needed.
#
# THRONG_DEMO_SECONDS (default 20) sets the length; THRONG_DEMO_SECONDS=0 runs the server
# until Ctrl-C, without bots. Extra arguments go to throng-server.
set -euo pipefail
cd "$(dirname "$0")/.."

# THRONG_BUILD_DIR: run an existing build tree instead (no build step), for development.
if [[ -z "${THRONG_BUILD_DIR:-}" ]]; then
  cmake --preset release >/dev/null
  cmake --build --preset release -j "$(nproc)" --target throng-server throng-bots
fi
seconds="${THRONG_DEMO_SECONDS:-20}"
server="${THRONG_BUILD_DIR:-./build/release}/server/app/throng-server"
bots="${THRONG_BUILD_DIR:-./build/release}/client/bots/throng-bots"
if [[ "${seconds}" == "0" ]]; then
  exec "${server}" --scene content/scenes/plaza.json "$@"
fi

out="$(mktemp -d)"
trap 'kill "${server_pid}" 2>/dev/null || true; rm -rf "${out}"' EXIT
# Any free port (logged by the server), so that a server already on 7777 does not matter.
"${server}" --scene content/scenes/plaza.json --seconds "${seconds}" --port 0 "$@" \
  2> >(tee "${out}/server.log" >&2) &
server_pid=$!
port=""
for _ in $(seq 1 300); do
  port="$(sed -n 's/.*listening on [0-9.]*:\([0-9]*\) (tcp+udp).*/\1/p' "${out}/server.log" | head -1)"
  [[ -n "${port}" ]] && break
  kill -0 "${server_pid}" 2>/dev/null || break
  sleep 0.1
done
bot_status=0
if [[ -n "${port}" ]]; then
  bot_seconds=$(( seconds > 6 ? seconds - 4 : 2 ))
  "${bots}" --server "127.0.0.1:${port}" --spectators 4 --players 2 --seconds "${bot_seconds}" \
    --log-level warn > "${out}/bots.txt" || bot_status=$?
fi
server_status=0
wait "${server_pid}" || server_status=$?

echo
echo "==== Throng demo summary ===="
grep -E '\] (summary|world|people|net):' "${out}/server.log" | sed 's/^.*\] \[info\] /server /' || true
if [[ -s "${out}/bots.txt" ]]; then
  echo "---- clients (throng-bots: 4 spectators, 2 players) ----"
  cat "${out}/bots.txt"
fi
if [[ "${server_status}" -ne 0 || "${bot_status}" -ne 0 ]]; then
  echo "demo failed: server exit ${server_status}, bots exit ${bot_status}" >&2
  exit 1
fi
