#!/usr/bin/env bash
# The Debian packages: one `cpack -G DEB` of the build into a temporary directory, then
# dpkg-deb shows for throng-server the executables, content, units with /usr and /etc paths, the
# settings as conffiles, Depends from dpkg-shlibdeps (plus adduser for postinst), and maintainer
# scripts that create the throng system user in group video; for throng-client its programs.
# Usage: package_test.sh BUILD_DIR. Exit 77 (skipped) without dpkg-deb or dpkg-shlibdeps.
set -euo pipefail
build="$1"
for tool in cpack dpkg-deb dpkg-shlibdeps; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool not found (dpkg-dev)"; exit 77; }
done
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

(cd "$build" && cpack -G DEB -D CPACK_OUTPUT_FILE_PREFIX="$tmp" -D CPACK_PACKAGE_DIRECTORY="$tmp/cpack" >"$tmp/cpack.log" 2>&1) ||
  { cat "$tmp/cpack.log"; fail "cpack"; }
server="$(ls "$tmp"/throng-server_*_amd64.deb 2>/dev/null || true)"
client="$(ls "$tmp"/throng-client_*_amd64.deb 2>/dev/null || true)"
[ -f "$server" ] || { ls "$tmp"; fail "no throng-server .deb"; }
[ -f "$client" ] || { ls "$tmp"; fail "no throng-client .deb"; }

dpkg-deb -c "$server" | awk '{print $6}' >"$tmp/server.files"
for f in ./usr/bin/throng-server ./usr/bin/throng-vision ./usr/bin/throng-eval \
         ./usr/bin/throng-calibrate ./usr/share/throng/scenes/plaza.json \
         ./usr/share/throng/models/head-slbp.json ./usr/share/throng/vision/default.json \
         ./usr/share/doc/throng/operations.md ./etc/throng/server.env ./etc/throng/vision.env \
         ./usr/lib/systemd/system/throng-server.service \
         ./usr/lib/systemd/system/throng-server@.service \
         ./usr/lib/systemd/system/throng-vision.service ./usr/lib/modules-load.d/throng.conf; do
  grep -qx "$f" "$tmp/server.files" || fail "throng-server lacks $f"
done
# Nothing of the client's, nothing outside /usr and /etc/throng.
if grep -q 'throng-client\|throng-bots\|throng-operator' "$tmp/server.files"; then fail "client programs in throng-server"; fi
if grep -v -E '^\./(usr/|etc/$|etc/throng/)' "$tmp/server.files" | grep -q .; then
  fail "throng-server installs outside /usr and /etc/throng: $(grep -v -E '^\./(usr/|etc/$|etc/throng/)' "$tmp/server.files" | head -3)"
fi

depends="$(dpkg-deb -f "$server" Depends)"
for dep in adduser libc6 libstdc++6 libopencv-core libopencv-videoio libsodium libspdlog; do
  [[ "$depends" == *"$dep"* ]] || fail "throng-server Depends lacks $dep: $depends"
done
[ "$(dpkg-deb -f "$server" Package)" = throng-server ] || fail "package name"

mkdir "$tmp/control" "$tmp/root"
dpkg-deb -e "$server" "$tmp/control"
dpkg-deb -x "$server" "$tmp/root"
for s in postinst prerm postrm; do
  [ -x "$tmp/control/$s" ] || fail "no executable $s"
  sh -n "$tmp/control/$s" || fail "$s does not parse"
done
grep -qx /etc/throng/server.env "$tmp/control/conffiles" || fail "server.env is not a conffile"
grep -qx /etc/throng/vision.env "$tmp/control/conffiles" || fail "vision.env is not a conffile"
grep -q 'adduser --quiet --system --group' "$tmp/control/postinst" || fail "postinst makes no system user"
grep -q 'adduser --quiet throng video' "$tmp/control/postinst" || fail "postinst does not add throng to video"
grep -q "wants/throng-server@\*.service" "$tmp/control/postrm" || fail "postrm leaves enabled instances behind on purge"

unit="$tmp/root/usr/lib/systemd/system/throng-server.service"
grep -qx 'ExecStart=/usr/bin/throng-server .*' "$unit" || fail "unit does not start /usr/bin/throng-server"
grep -qx 'EnvironmentFile=/etc/throng/server.env' "$unit" || fail "unit does not read /etc/throng/server.env"
grep -qx 'User=throng' "$unit" || fail "unit does not run as throng"
[ "$(stat -c %a "$tmp/root/etc/throng/server.env")" = 600 ] || fail "server.env is not root-only"

dpkg-deb -c "$client" | awk '{print $6}' >"$tmp/client.files"
for f in ./usr/bin/throng-client ./usr/bin/throng-bots ./usr/bin/throng-operator; do
  grep -qx "$f" "$tmp/client.files" || fail "throng-client lacks $f"
done
client_depends="$(dpkg-deb -f "$client" Depends)"
[[ "$client_depends" == *libglfw3* ]] || fail "throng-client Depends lacks libglfw3: $client_depends"

echo "packages ok: $(basename "$server") ($(stat -c %s "$server") bytes), $(basename "$client") ($(stat -c %s "$client") bytes)"
echo "throng-server Depends: $depends"
