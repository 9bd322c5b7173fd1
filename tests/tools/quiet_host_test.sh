#!/usr/bin/env bash
# tools/quiet_host.sh against a directory laid out as /sys: the monitors that were on are off
# while the command runs and on again after it (whatever its status), one that was off stays
# off, and the command's exit status is the script's.
set -u
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
root="$(mktemp -d)"
trap 'rm -rf "$root"' EXIT
k="$root/kernel/mm/damon/admin/kdamonds"
mkdir -p "$k/0" "$k/1"
echo on > "$k/0/state"
echo off > "$k/1/state"
failures=0
check() {  # check <what> <want> <got>
  if [ "$2" != "$3" ]; then
    echo "FAIL: $1: want '$2', got '$3'"
    failures=$((failures + 1))
  else
    echo "ok: $1 = '$3'"
  fi
}
during="$(HPT_SYSFS_ROOT="$root" "$here/tools/quiet_host.sh" sh -c "cat '$k/0/state' '$k/1/state' | tr '\n' ' '" 2>/dev/null)"
check "states while the command runs" "off off " "$during"
check "monitor 0 after" "on" "$(cat "$k/0/state")"
check "monitor 1 after" "off" "$(cat "$k/1/state")"
HPT_SYSFS_ROOT="$root" "$here/tools/quiet_host.sh" sh -c 'exit 7' 2>/dev/null
check "exit status of a failing command" "7" "$?"
check "monitor 0 after a failing command" "on" "$(cat "$k/0/state")"
HPT_SYSFS_ROOT="$root" "$here/tools/quiet_host.sh" 2>/dev/null
check "exit status without a command" "2" "$?"
# Interrupted: the command is stopped and the monitor restarted.
HPT_SYSFS_ROOT="$root" "$here/tools/quiet_host.sh" sleep 61.7 2>/dev/null &
script=$!
for _ in $(seq 100); do [ "$(cat "$k/0/state")" = "off" ] && break; sleep 0.05; done
check "monitor 0 while sleeping" "off" "$(cat "$k/0/state")"
kill -TERM "$script"
wait "$script"
check "exit status when terminated" "143" "$?"
check "monitor 0 after SIGTERM" "on" "$(cat "$k/0/state")"
sleep 0.2
check "the command was stopped" "" "$(pgrep -fx 'sleep 61.7')"
check "stdin reaches the command" "hello" "$(echo hello | HPT_SYSFS_ROOT="$root" "$here/tools/quiet_host.sh" cat 2>/dev/null)"
[ "$failures" -eq 0 ]
