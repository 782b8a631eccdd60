#!/usr/bin/env bash
# The install layout, and the installed throng-server running from it without the source tree:
# one `cmake --install` into a temporary prefix (not /usr, so ETC is PREFIX/etc), then
#   - every file the layout promises (ThrongInstall.cmake) is there, the settings root-only;
#   - the units name the installed binaries and settings, `systemd-analyze verify` is silent and
#     `systemd-analyze security` rates their exposure at most 2.0;
#   - the server started the way throng-server.service starts it (server.env, ExecStart), from an
#     empty working directory, loads the scene and the head model from PREFIX/share/throng;
#   - THRONG_CONTENT_DIR comes before the installed content.
# Usage: install_test.sh BUILD_DIR. Servers listen on loopback; every run is bounded.
set -euo pipefail
build="$1"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" 2>&1 ||
  { cat "$tmp/install.log"; fail "cmake --install"; }

for f in bin/throng-server bin/throng-vision bin/throng-eval bin/throng-calibrate \
         bin/throng-client bin/throng-bots bin/throng-operator \
         share/throng/scenes/plaza.json share/throng/scenes/plaza_10k.json \
         share/throng/vision/default.json share/throng/models/head-slbp.json \
         share/doc/throng/operations.md share/doc/throng/SPEC.md share/doc/throng/README.md \
         etc/throng/server.env etc/throng/vision.env \
         lib/systemd/system/throng-server.service lib/systemd/system/throng-server@.service \
         lib/systemd/system/throng-vision.service lib/modules-load.d/throng.conf; do
  [ -e "$prefix/$f" ] || fail "missing $f"
done
for f in throng-server throng-vision throng-client; do
  [ -x "$prefix/bin/$f" ] || fail "bin/$f not executable"
done
# Secrets live in the settings: root (systemd) reads them, nobody else.
for f in server.env vision.env; do
  mode="$(stat -c %a "$prefix/etc/throng/$f")"
  [ "$mode" = 600 ] || fail "etc/throng/$f has mode $mode, expected 600"
done

units="$prefix/lib/systemd/system"
grep -qx "ExecStart=$prefix/bin/throng-server .*" "$units/throng-server.service" ||
  fail "throng-server.service does not start $prefix/bin/throng-server"
grep -qx "EnvironmentFile=$prefix/etc/throng/server.env" "$units/throng-server.service" ||
  fail "throng-server.service does not read $prefix/etc/throng/server.env"
grep -qx "EnvironmentFile=$prefix/etc/throng/server-%i.env" "$units/throng-server@.service" ||
  fail "throng-server@.service does not read server-%i.env"
grep -qx "ExecStart=$prefix/bin/throng-vision .*" "$units/throng-vision.service" ||
  fail "throng-vision.service does not start $prefix/bin/throng-vision"
grep -qx "DeviceAllow=char-video4linux rw" "$units/throng-vision.service" ||
  fail "throng-vision.service cannot open /dev/video*"
if grep -q '@THRONG_' "$units"/*.service; then fail "an unit still has a @THRONG_…@ placeholder"; fi
[ -f "$prefix/share/doc/throng/examples/gpu.conf" ] || fail "the GPU drop-in is not installed"
grep -qx "MemoryDenyWriteExecute=yes" "$units/throng-server.service" ||
  fail "throng-server.service lost MemoryDenyWriteExecute (only the GPU drop-in lifts it)"

if command -v systemd-analyze >/dev/null; then
  cp "$units/throng-server@.service" "$tmp/throng-server@foyer.service"
  # Silent means valid: unknown keys and bad values are warnings with exit status 0.
  out="$(systemd-analyze verify "$units/throng-server.service" "$units/throng-vision.service" \
         "$tmp/throng-server@foyer.service" 2>&1)" || fail "systemd-analyze verify: $out"
  [ -z "$out" ] || fail "systemd-analyze verify: $out"
  # The hardening stays: exposure at most 2.0 of 10 (1.6 when written; docs/operations.md).
  for unit in throng-server throng-vision; do
    if rating="$(systemd-analyze security --offline=yes "$units/$unit.service" 2>/dev/null |
                 sed -n 's/.*Overall exposure level for .*: \([0-9.]*\) .*/\1/p')" && [ -n "$rating" ]; then
      awk -v r="$rating" 'BEGIN { exit !(r <= 2.0) }' || fail "$unit exposure $rating > 2.0"
    else
      echo "systemd-analyze security --offline unavailable: $unit not rated"
    fi
  done
else
  echo "systemd-analyze not found: units not verified"
fi

# The service's command line: server.env's values (KEY=value lines, as systemd reads them), with
# ports and addresses made loopback and free for the test, and ExecStart's ${VAR}/$VAR expanded.
mkdir "$tmp/cwd"
(
  set -a
  # shellcheck disable=SC1091
  . "$prefix/etc/throng/server.env"
  set +a
  THRONG_BIND=127.0.0.1 THRONG_PORT=0 THRONG_HTTP_PORT=0 THRONG_HTTP_BIND=127.0.0.1
  THRONG_ARGS="--seconds 2 --status-interval 5"
  exec_start="$(sed -n 's/^ExecStart=//p' "$units/throng-server.service")"
  cmd="$(printf '%s' "$exec_start" | sed -E 's/\$\{([A-Z_]+)\}/"${\1}"/g')"
  cd "$tmp/cwd"
  eval "env -u THRONG_CONTENT_DIR $cmd" >"$tmp/server.log" 2>&1
) || { cat "$tmp/server.log"; fail "the installed server, started as the unit starts it, failed"; }
grep -q "scene 'plaza' loaded from $prefix/share/throng/scenes/plaza.json" "$tmp/server.log" ||
  { cat "$tmp/server.log"; fail "the scene did not come from $prefix/share/throng"; }
grep -q "head model $prefix/share/throng/" "$tmp/server.log" ||
  { cat "$tmp/server.log"; fail "the head model did not come from $prefix/share/throng"; }
grep -q "http listening on 127.0.0.1:" "$tmp/server.log" || fail "no HTTP endpoint"
grep -q "summary: ticks" "$tmp/server.log" || fail "the server did not run to its end"

# throng-vision as its unit starts it, from the shipped vision.env and from one kept from
# before camera names (a conffile stays as the host edited it: a Hello name with a space, no
# THRONG_VISION_CAMERA_NAME). Both run (the camera named from its URI, no server to reach); a
# camera name that breaks the rule exits with a code the unit does not restart on.
vision_as_unit() {  # ENV_FILE LOG [VAR=value ...]: the exit status
  local env_file="$1" log="$2"
  shift 2
  (
    # KEY=value lines as systemd reads them: the rest of the line is the value, spaces and all.
    while IFS= read -r line; do export "${line?}"; done < <(grep -E '^[A-Z_]+=' "$env_file")
    THRONG_VISION_SERVER=127.0.0.1:9 THRONG_VISION_CAMERA=synthetic:people=1 THRONG_VISION_CAMERA_FILE=
    THRONG_VISION_ARGS="--seconds 1"
    for kv in "$@"; do export "${kv?}"; done
    exec_start="$(sed -n 's/^ExecStart=//p' "$units/throng-vision.service")"
    cmd="$(printf '%s' "$exec_start" | sed -E 's/\$\{([A-Z_]+)\}/"${\1}"/g')"
    cd "$tmp/cwd"
    set +u  # systemd expands an unset ${VAR} to an empty argument
    eval "env -u THRONG_CONTENT_DIR $cmd" >"$log" 2>&1
  )
}
vision_as_unit "$prefix/etc/throng/vision.env" "$tmp/vision.log" ||
  { cat "$tmp/vision.log"; fail "the installed throng-vision, started as the unit starts it, failed"; }
grep -q "vision: camera synthetic-people-1 (synthetic:people=1) running" "$tmp/vision.log" ||
  { cat "$tmp/vision.log"; fail "throng-vision did not name its camera from the URI"; }
grep -v '^THRONG_VISION_CAMERA_NAME=' "$prefix/etc/throng/vision.env" |
  sed 's/^THRONG_VISION_NAME=.*/THRONG_VISION_NAME=north gate/' >"$tmp/old-vision.env"
vision_as_unit "$tmp/old-vision.env" "$tmp/old-vision.log" ||
  { cat "$tmp/old-vision.log"; fail "throng-vision fails with a vision.env from before camera names"; }
status=0
vision_as_unit "$prefix/etc/throng/vision.env" "$tmp/bad-name.log" \
  "THRONG_VISION_CAMERA_NAME=north gate" || status=$?
prevent="$(sed -n 's/^RestartPreventExitStatus=//p' "$units/throng-vision.service")"
case " $prevent " in
  *" $status "*) ;;
  *) cat "$tmp/bad-name.log"; fail "a bad camera name exits $status, which the unit restarts on ($prevent)" ;;
esac
grep -q -- "--camera-name 'north gate': must be" "$tmp/bad-name.log" ||
  { cat "$tmp/bad-name.log"; fail "the bad camera name is not reported"; }

# THRONG_CONTENT_DIR first: a copy of the content, one scene renamed inside.
cp -r "$prefix/share/throng" "$tmp/content"
sed -i 's/"name": *"hall"/"name": "custom hall"/' "$tmp/content/scenes/hall.json"
(cd "$tmp/cwd" && THRONG_CONTENT_DIR="$tmp/content" "$prefix/bin/throng-server" \
   --scene scenes/hall.json --no-net --no-vision --ticks 30 --as-fast-as-possible \
   >"$tmp/env.log" 2>&1) || { cat "$tmp/env.log"; fail "server with THRONG_CONTENT_DIR"; }
grep -q "scene 'custom hall' loaded from $tmp/content/scenes/hall.json" "$tmp/env.log" ||
  { cat "$tmp/env.log"; fail "THRONG_CONTENT_DIR was not searched first"; }

# A name found nowhere: the message says where the server looked.
if (cd "$tmp/cwd" && "$prefix/bin/throng-server" --scene scenes/none.json --no-net >"$tmp/missing.log" 2>&1); then
  fail "a missing scene did not fail"
fi
grep -q "scene file not found: scenes/none.json (looked in the working directory, $prefix/share/throng" \
  "$tmp/missing.log" || { cat "$tmp/missing.log"; fail "the message does not name the installed content"; }
# ... and only there: an installed server never falls back to the tree it was built from.
source_tree="$(cd "$(dirname "$0")/../.." && pwd)"
if grep -q "$source_tree/content" "$tmp/missing.log"; then
  cat "$tmp/missing.log"; fail "the installed server searched the source tree"
fi
echo "install layout ok: $prefix"
