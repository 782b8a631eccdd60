#!/usr/bin/env bash
# Fuzz smoke run: builds the libFuzzer targets with clang in build/fuzz and runs each for a
# short while (FUZZ_SECONDS, default 20) on a copy of its seed corpus (the repository's corpus
# is never written). Exits non-zero when a target crashes, leaks or trips a sanitizer; skips
# (exit 0, with a message) when clang++ or libFuzzer is not available.
set -euo pipefail
cd "$(dirname "$0")/../.."

seconds=${FUZZ_SECONDS:-20}
cxx=${FUZZ_CXX:-clang++}
if ! command -v "${cxx}" >/dev/null 2>&1; then
  echo "fuzz smoke: SKIPPED (${cxx} not found)"
  exit 0
fi
probe=$(mktemp -d)
trap 'rm -rf "${probe}"' EXIT
printf '#include <cstddef>\n#include <cstdint>\nextern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n' \
  >"${probe}/p.cpp"
if ! "${cxx}" -fsanitize=fuzzer "${probe}/p.cpp" -o "${probe}/p" >/dev/null 2>&1; then
  echo "fuzz smoke: SKIPPED (${cxx} has no libFuzzer: install the clang runtime, libclang-rt-dev)"
  exit 0
fi

echo "=== fuzz: configure and build (build/fuzz, ${cxx})"
cmake -S . -B build/fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="${cxx}" \
  -DTHRONG_FUZZ=ON -DTHRONG_BUILD_BENCHMARKS=OFF -DTHRONG_NATIVE=OFF >/dev/null
cmake --build build/fuzz -j "$(nproc)" --target throng_fuzz

status=0
for target in fuzz_snapshot fuzz_frames fuzz_packets fuzz_tuio_input; do
  corpus=$(basename "${target#fuzz_}")
  work="${probe}/${target}"
  mkdir -p "${work}/corpus" "${work}/artifacts"
  cp tests/fuzz/corpus/"${corpus}"/* "${work}/corpus/"
  echo "=== fuzz: ${target} for ${seconds} s"
  if ! build/fuzz/tests/"${target}" -max_total_time="${seconds}" -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="${work}/artifacts/" -print_final_stats=1 "${work}/corpus" \
      >"${work}/log" 2>&1; then
    echo "fuzz: ${target} FAILED; last lines of its log:"
    tail -n 40 "${work}/log"
    mkdir -p build/fuzz/crashes
    cp "${work}"/artifacts/* build/fuzz/crashes/ 2>/dev/null || true
    echo "fuzz: crashing inputs copied to build/fuzz/crashes/"
    status=1
  else
    grep -E "stat::number_of_executed_units|Done" "${work}/log" | tail -n 2 || true
  fi
done
if [[ ${status} -eq 0 ]]; then echo "=== fuzz smoke passed"; fi
exit "${status}"
