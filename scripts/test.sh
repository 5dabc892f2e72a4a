#!/usr/bin/env bash
# Quick start, command 2 (and what CI runs): installs the dependencies, builds, and runs the whole
# test suite twice — a Release build, then an AddressSanitizer + UBSan build with clang-14 —
# followed by a short fuzzing smoke run of every reader.
#   FUZZ_SECONDS=0 bash scripts/test.sh    skips the fuzzing smoke run
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
start=$SECONDS

bash scripts/install-deps.sh

echo "== Release build and tests"
bash scripts/build.sh
release_log=$(mktemp)
trap 'rm -f "$release_log"' EXIT
ctest --test-dir build --output-on-failure --parallel "$jobs" | tee "$release_log"

echo "== AddressSanitizer + UBSan build (clang-14) and tests"
CC=clang-14 CXX=clang++-14 cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DREFLECTOR_SANITIZE=ON >/dev/null
cmake --build build-asan --parallel "$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure --parallel "$jobs"

fuzz_seconds=${FUZZ_SECONDS:-20}
if [ "$fuzz_seconds" -gt 0 ]; then
  echo "== Fuzzing smoke run (${fuzz_seconds}s per reader)"
  bash scripts/fuzz.sh "$fuzz_seconds"
fi

echo "== all tests done in $((SECONDS - start))s"
# The Release summary again last, so that the closing line counts every test.
grep -A2 "tests passed" "$release_log"
