#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) in build/fuzz and runs each for a
# bounded number of inputs from its seed corpus under tests/fuzz/corpus/<name>/.
# Usage: tools/run_fuzzers.sh [runs-per-target]   (default 20000). Exit non-zero on any crash.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs="${1:-20000}"
cd "$here"
tools/configure_preset.sh fuzz
targets=$(sed -n 's/^ *hpt_add_fuzzer(NAME \([a-z0-9_]*\).*/\1/p' tests/fuzz/CMakeLists.txt)
if [ -z "$targets" ]; then echo "no fuzz targets"; exit 0; fi
cmake --build --preset fuzz --target $targets
for t in $targets; do
  corpus="$here/tests/fuzz/corpus/$t"
  work="$here/build/fuzz/corpus_work/$t"
  mkdir -p "$work"
  [ -d "$corpus" ] && cp -n "$corpus"/* "$work"/ 2>/dev/null || true
  echo "fuzz: $t, $runs inputs"
  "$here/build/fuzz/fuzz/$t" -runs="$runs" -seed=1 -max_len=4096 -print_final_stats=1 "$work" 2>&1 | tail -n 12
done
echo "fuzz: all targets ran $runs inputs with no crash"
