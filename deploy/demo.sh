#!/usr/bin/env bash
# The main job on its built-in default: builds Release and runs the server on the default
# scene (content/scenes/plaza.json: 2,000 virtual agents in groups, and the scene's synthetic
# overhead camera with 12 people walking, the lights switched off at 9 s and on at 12 s) in
# real time, headless, printing a status line every second. The vision stage runs on its own
# thread; the people it tracks enter the crowd as leaders with virtual teammates, and become
# ghosts the simulation carries on while the camera loses them. Two load-test bots play
# (steering their own leaders), and the render client (throng-client) watches headless and
# records the run: out/demo.mp4 and, from its last frame, out/demo.png. With --window it
# opens a real window instead (a display is needed). The run ends with where the files are
# and a summary of the server, the render client and the bots. No camera or display needed.
#
# THRONG_DEMO_SECONDS (default 20) sets the length; THRONG_DEMO_SECONDS=0 runs the server
# until Ctrl-C (with --window, until the window is closed). --window is the script's own;
# every other argument goes to throng-server. The server also serves the browser spectator on
# a free HTTP port (--http 0); the script prints its address.
#
# The client records 1280x720 at 20 fps without MSAA (THRONG_DEMO_SIZE, THRONG_DEMO_FPS,
# THRONG_DEMO_MSAA; discs and text are antialiased in their shaders, and 4x MSAA costs
# llvmpipe 2-2.5x); the PNG is its last frame (THRONG_DEMO_PNG_SIZE draws it again at another
# size). On the 2-core machine this was written on, that costs the client about 0.5 of a core
# (drawing ~10 ms and H.264 encoding ~15 ms a frame) beside the server's ~0.4 and the bots',
# and the server was late on 21 and 26 ticks of 1,200, as many as without the client
# (docs/client.md has the figures).
# The client also runs at the lowest CPU priority (nice 19): when the machine is short of
# time, its video repeats frames (its length stays real) rather than the server falling behind.
set -euo pipefail
cd "$(dirname "$0")/.."

window=0
server_args=()
for arg in "$@"; do
  if [[ "${arg}" == "--window" ]]; then window=1; else server_args+=("${arg}"); fi
done

# THRONG_BUILD_DIR: run an existing build tree instead (no build step), for development.
if [[ -z "${THRONG_BUILD_DIR:-}" ]]; then
  cmake --preset release >/dev/null
  cmake --build --preset release -j "$(nproc)" --target throng-server throng-bots throng-client
fi
build="${THRONG_BUILD_DIR:-./build/release}"
server="${build}/server/app/throng-server"
bots="${build}/client/bots/throng-bots"
client="${build}/client/app/throng-client"
seconds="${THRONG_DEMO_SECONDS:-20}"
size="${THRONG_DEMO_SIZE:-1280x720}"
fps="${THRONG_DEMO_FPS:-20}"
msaa="${THRONG_DEMO_MSAA:-0}"
png_size="${THRONG_DEMO_PNG_SIZE:-1280x720}"
width="${size%x*}"
height="${size#*x}"

if [[ "${seconds}" == "0" && "${window}" == "0" ]]; then
  exec "${server}" --scene content/scenes/plaza.json "${server_args[@]}"
fi

tmp="$(mktemp -d -t throng-demo.XXXXXX)"
server_pid=""
cleanup() {
  [[ -n "${server_pid}" ]] && kill "${server_pid}" 2>/dev/null || true
  rm -rf "${tmp}"
}
trap cleanup EXIT
server_seconds=()
[[ "${seconds}" != "0" ]] && server_seconds=(--seconds "${seconds}")
# Any free port (logged by the server), so that a server already on 7777 does not matter.
# The log exists before the server starts: tee creates it only when it gets round to it, and
# reading a missing file would end the script here (set -e, pipefail).
: > "${tmp}/server.log"
"${server}" --scene content/scenes/plaza.json "${server_seconds[@]}" --port 0 --http 0 \
  "${server_args[@]}" 2> >(tee "${tmp}/server.log" >&2) &
server_pid=$!
port=""
for _ in $(seq 1 300); do
  port="$(sed -n 's/.*listening on [0-9.]*:\([0-9]*\) (tcp+udp).*/\1/p' "${tmp}/server.log" |
    head -1 || true)"
  [[ -n "${port}" ]] && break
  kill -0 "${server_pid}" 2>/dev/null || break
  sleep 0.1
done

http_port=""
for _ in $(seq 1 30); do  # logged just after the game port
  http_port="$(sed -n 's/.*http listening on [0-9.]*:\([0-9]*\).*/\1/p' "${tmp}/server.log" |
    head -1 || true)"
  [[ -n "${http_port}" || -z "${port}" ]] && break
  sleep 0.1
done
if [[ -n "${http_port}" ]]; then
  echo "demo: watch in a browser at http://127.0.0.1:${http_port}/ (metrics at /metrics)"
fi

mkdir -p out
rm -f out/demo.mp4 out/demo.png
bot_status=0
client_status=0
if [[ -n "${port}" ]]; then
  if [[ "${seconds}" == "0" ]]; then  # --window until it is closed, then the server stops
    "${client}" --server "127.0.0.1:${port}" --window --width "${png_size%x*}" \
      --height "${png_size#*x}" \
      || client_status=$?
    kill -INT "${server_pid}" 2>/dev/null || true
  else
    # The clients stop a little before the server, so the last frame still shows the world.
    client_seconds=$(( seconds > 6 ? seconds - 3 : 3 ))
    # The players stay a second longer than the render client, so its last frame shows them.
    "${bots}" --server "127.0.0.1:${port}" --spectators 0 --players 2 \
      --seconds "$(( client_seconds + 1 ))" --log-level warn > "${tmp}/bots.txt" &
    bots_pid=$!
    if [[ "${window}" == "1" ]]; then
      "${client}" --server "127.0.0.1:${port}" --window --seconds "${client_seconds}" \
        --width "${png_size%x*}" --height "${png_size#*x}" 2> >(tee "${tmp}/client.log" >&2) \
        || client_status=$?
    else
      nice -n 19 "${client}" --server "127.0.0.1:${port}" --headless \
        --seconds "${client_seconds}" --width "${width}" --height "${height}" --fps "${fps}" \
        --msaa "${msaa}" \
        --png out/demo.png --png-width "${png_size%x*}" --png-height "${png_size#*x}" \
        --video out/demo.mp4 2> >(tee "${tmp}/client.log" >&2) \
        || client_status=$?
    fi
    wait "${bots_pid}" || bot_status=$?
  fi
fi
server_status=0
wait "${server_pid}" || server_status=$?
server_pid=""

echo
if [[ -s out/demo.mp4 || -s out/demo.png ]]; then
  echo "==== Throng demo files ===="
  for f in out/demo.mp4 out/demo.png; do
    [[ -s "${f}" ]] && echo "$(realpath "${f}") ($(du -h "${f}" | cut -f1))"
  done
fi
echo
echo "==== Throng demo summary ===="
grep -E '\] (summary|world|people|net):' "${tmp}/server.log" | sed 's/^.*\] \[info\] /server /' || true
if [[ -s "${tmp}/client.log" ]]; then
  if [[ "${window}" == "1" ]]; then
    echo "---- render client (throng-client, a ${png_size} window) ----"
  else
    echo "---- render client (throng-client, headless ${size} at ${fps} fps) ----"
  fi
  grep -E 'throng-client: ' "${tmp}/client.log" | sed 's/^.*\] throng-client: /client /' || true
fi
if [[ -s "${tmp}/bots.txt" ]]; then
  echo "---- players (throng-bots: 2 players) ----"
  cat "${tmp}/bots.txt"
fi
if [[ "${server_status}" -ne 0 || "${bot_status}" -ne 0 || "${client_status}" -ne 0 ]]; then
  echo "demo failed: server exit ${server_status}, bots exit ${bot_status}," \
    "client exit ${client_status}" >&2
  exit 1
fi
if [[ -z "${port}" ]]; then
  echo "demo failed: the server never said which port it listens on (see its log above)" >&2
  exit 1
fi
if [[ "${window}" == "0" && "${seconds}" != "0" && ( ! -s out/demo.mp4 || ! -s out/demo.png ) ]]
then
  echo "demo failed: the render client wrote no out/demo.mp4 or out/demo.png" >&2
  exit 1
fi
