#!/usr/bin/env bash
# Fuzzes every photometric reader with libFuzzer for SECONDS each (default 60), seeded with the
# third-party files in ../shared/data/photometry and the project's own (assets/lamps, assets/samples).
#   bash scripts/fuzz.sh [SECONDS] [READER...]      READER: ies eulumdat cgamma (default all)
# Crashes are written to fuzz-corpus/crashes/; the script exits 1 if any reader crashed.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
readers=("$@")
[ ${#readers[@]} -gt 0 ] || readers=(ies eulumdat cgamma)

build=build-fuzz
CC=clang-14 CXX=clang++-14 cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREFLECTOR_FUZZ=ON >/dev/null
cmake --build "$build" --target $(printf 'fuzz_%s ' "${readers[@]}") >/dev/null

shared=../shared/data/photometry
mkdir -p fuzz-corpus/crashes
status=0
for reader in "${readers[@]}"; do
  corpus=fuzz-corpus/$reader
  mkdir -p "$corpus"
  case $reader in
    ies) cp -n "$shared"/ies/* "$corpus"/ 2>/dev/null || true; cp -n assets/lamps/*.ies "$corpus"/ ;;
    eulumdat) cp -n "$shared"/ldt/* "$corpus"/ 2>/dev/null || true; cp -n assets/lamps/*.ldt "$corpus"/ ;;
    cgamma) cp -n assets/samples/*.cgamma "$corpus"/ ;;
  esac
  echo "fuzz: $reader for ${seconds}s ($(ls "$corpus" | wc -l) seeds)"
  if ! "$build/fuzz/fuzz_$reader" "$corpus" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
      -artifact_prefix=fuzz-corpus/crashes/"$reader"- -print_final_stats=0 >"fuzz-corpus/$reader.log" 2>&1; then
    echo "fuzz: $reader CRASHED — see fuzz-corpus/$reader.log and fuzz-corpus/crashes/"
    tail -30 "fuzz-corpus/$reader.log"
    status=1
  else
    grep -E "^#[0-9]+.*DONE" "fuzz-corpus/$reader.log" | tail -1 || tail -1 "fuzz-corpus/$reader.log"
  fi
done
exit $status
