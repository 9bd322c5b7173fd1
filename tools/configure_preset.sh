#!/usr/bin/env bash
# Configures build/<preset> from CMakePresets.json. A build tree that an earlier checkout made with
# another generator (Unix Makefiles, before Ninja) cannot be reconfigured in place, so its cache is
# dropped first and the tree is configured afresh.
#   tools/configure_preset.sh <preset>
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
preset="${1:?usage: tools/configure_preset.sh <preset>}"
cache="build/$preset/CMakeCache.txt"
if [ -f "$cache" ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$cache"; then
  echo "build/$preset was made with another generator: configuring it afresh"
  rm -rf "build/$preset/CMakeCache.txt" "build/$preset/CMakeFiles"
fi
cmake --preset "$preset" >/dev/null
