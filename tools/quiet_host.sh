#!/usr/bin/env bash
# tools/quiet_host.sh <command> [args...]
#
# Runs a command with this machine's DAMON memory monitors paused and puts each one back as it
# was afterwards, also when the command fails or is interrupted; exits with the command's status.
# On the project's 2-vCPU virtual machine every DAMON sampling pass (each 500 ms) stalled the
# replay's and its subscribers' threads for about 1.2 ms (README, "Replay timing"), so timing
# measurements are taken with it paused. Needs write access to the monitors' state files (root);
# without it the command runs with them as they are, and the script says so.
# HPT_SYSFS_ROOT (default /sys) is for the script's own test.
set -uo pipefail
if [ $# -eq 0 ]; then
  echo "usage: tools/quiet_host.sh <command> [args...]" >&2
  exit 2
fi
root="${HPT_SYSFS_ROOT:-/sys}"
paused=()
resume() {
  local s
  for s in "${paused[@]}"; do
    echo on > "$s" 2>/dev/null || echo "quiet_host: could not restart $s (echo on > $s)" >&2
  done
  paused=()
}
trap resume EXIT
for s in "$root"/kernel/mm/damon/admin/kdamonds/*/state; do
  [ -f "$s" ] || continue
  [ "$(cat "$s" 2>/dev/null)" = "on" ] || continue
  if echo off > "$s" 2>/dev/null; then
    paused+=("$s")
    echo "quiet_host: paused $s" >&2
  else
    echo "quiet_host: cannot pause $s (needs root): running with it on" >&2
  fi
done
# In the background, so that a signal to this script is passed on at once (bash runs a trap only
# after its foreground command ends); standard input stays the command's.
"$@" <&0 &
child=$!
trap 'kill -TERM "$child" 2>/dev/null' INT TERM
while :; do
  wait "$child"
  status=$?
  kill -0 "$child" 2>/dev/null || break
done
resume
exit $status
