#!/usr/bin/env bash
# Builds and runs every test twice: a Release build with warnings as errors, then an
# AddressSanitizer + UndefinedBehaviorSanitizer build, then a short libFuzzer run of the
# protocol decoders. This is the README's test command
# (after deploy/install-deps.sh --tests) and what CI runs. The sanitizer pass leaves out the
# scores on real footage (tests named RealFootage*, CMakePresets.json): minutes of decoding
# video under ASan for code the synthetic tests already run there.
set -euo pipefail
cd "$(dirname "$0")/.."

jobs=$(nproc)
for preset in ci asan; do
  echo "=== ${preset}: configure and build"
  cmake --preset "${preset}" >/dev/null
  cmake --build --preset "${preset}" -j "${jobs}"
  echo "=== ${preset}: test"
  ctest --preset "${preset}" -j "${jobs}"
done
# libFuzzer smoke run of the protocol decoders (clang; skips itself when clang is missing).
echo "=== fuzz: smoke run"
./tests/fuzz/smoke.sh
echo "=== all test configurations passed"
