#!/usr/bin/env bash
# Installs every Debian 12 package Throng needs, for every module (server, vision,
# networking, client, tools, tests). Idempotent: packages already present are skipped,
# so running it again costs a few seconds. This is the project's only install step.
#
#   --tests   also the learned head detector's training packages (PyTorch, ONNX, OpenCV's
#             Python module): the tests train a small network; the server never needs them.
set -euo pipefail

with_tests=0
for arg in "$@"; do
  case "$arg" in
    --tests) with_tests=1 ;;
    *) echo "install-deps: unknown option $arg (known: --tests)" >&2; exit 2 ;;
  esac
done

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git clang-format
  # server: vision, maths, networking, logging, options
  libopencv-dev libeigen3-dev libboost-dev libboost-system-dev libv4l-dev v4l-utils
  nlohmann-json3-dev libspdlog-dev libfmt-dev libcli11-dev libsodium-dev liblo-dev
  # client: window, headless GL, UI, images
  libglfw3-dev libegl-dev libgl-dev libgles-dev libegl1-mesa-dev libgl1-mesa-dri
  libimgui-dev libstb-dev xvfb
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # browser spectator tests: the JS decoder under Node, the page in headless Chromium
  nodejs chromium chromium-driver
  # packages and deploy tests: dpkg-shlibdeps (cpack's Depends), systemd-analyze (units), PyYAML
  dpkg-dev systemd python3-yaml
  # fuzzing (libFuzzer comes with clang's runtime)
  clang libclang-rt-14-dev
)
if [ "$with_tests" -eq 1 ]; then
  # training the head network (content/tools/train-head-cnn), CPU only, Debian's Python
  packages+=(python3-torch python3-onnx python3-opencv python3-numpy)
fi

missing=()
for p in "${packages[@]}"; do
  # dpkg-query's status line is "install ok installed" only for a complete install.
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
