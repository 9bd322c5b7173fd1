#!/usr/bin/env bash
# Installs the Debian packages HumanPT builds and tests with; does nothing when all are present.
# Usage: tools/setup.sh [--with-test-tools]   (the flag also installs the npm test tools)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libeigen3-dev libopencv-dev libceres-dev libyaml-cpp-dev libcli11-dev
  libzstd-dev liblz4-dev zstd
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev lld
  iproute2
  libssl-dev openssl
  libaravis-dev aravis-tools libusb-1.0-0-dev   # libusb: named by aravis-0.8.pc
  libcivetweb-dev nlohmann-json3-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# Node.js and npm (for the independent MCAP reader test) may come from another source than
# Debian's packages (whose nodejs conflicts with a bundled npm): only install them when absent.
if ! command -v node >/dev/null 2>&1; then missing+=(nodejs); fi
if ! command -v npm >/dev/null 2>&1; then missing+=(npm); fi

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#packages[@]} Debian packages present"
fi

if [ "${1:-}" = "--with-test-tools" ]; then
  here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  # Each JavaScript test folder installs its npm test tools (package-lock.json pins them): when
  # they are missing, or the lock file is newer than what npm installed from it.
  for js in mcap_js:@mcap/core weld_job_js:ajv console:playwright-core; do
    dir="$here/tests/system/${js%%:*}"
    if [ -f "$dir/package.json" ] && { [ ! -d "$dir/node_modules/${js#*:}" ] ||
         [ "$dir/package-lock.json" -nt "$dir/node_modules/.package-lock.json" ]; }; then
      echo "setup: installing the npm test tools in $dir"
      (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
    fi
  done
  # The console's browser tests drive Debian's chromium through playwright-core (no browser download).
  if ! dpkg-query -W -f='${Status}' chromium 2>/dev/null | grep -q "install ok installed"; then
    echo "setup: installing chromium for the console's browser tests"
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends chromium
  fi
fi
