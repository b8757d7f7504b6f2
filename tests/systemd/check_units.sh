#!/usr/bin/env bash
# The shipped units must verify with an empty stderr (systemd-analyze verify exits 0 even on
# unknown keys, so stderr is what tells) and have a security exposure <= 2.0.
# check_units.sh UNIT_DIR
set -euo pipefail
dir=$1
command -v systemd-analyze >/dev/null || { echo "systemd-analyze missing (package systemd)"; exit 1; }
err=$(systemd-analyze verify "$dir/omninavd.service" "$dir/omninavd.socket" 2>&1 >/dev/null) || {
  echo "systemd-analyze verify failed:"; echo "$err"; exit 1; }
if [ -n "$err" ]; then
  echo "systemd-analyze verify printed to stderr:"; echo "$err"; exit 1
fi
out=$(systemd-analyze security --offline=yes --threshold=20 "$dir/omninavd.service" 2>&1) || {
  echo "$out" | grep -E "✗|Overall"; echo "exposure above 2.0"; exit 1; }
echo "$out" | grep "Overall"
# Facts the daemon depends on.
grep -q '^Type=notify' "$dir/omninavd.service"
grep -q '^WatchdogSec=' "$dir/omninavd.service"
grep -q '^RuntimeDirectoryPreserve=yes' "$dir/omninavd.service"
grep -q '^RestrictAddressFamilies=.*AF_CAN' "$dir/omninavd.service"
grep -q '^DeviceAllow=char-video4linux' "$dir/omninavd.service"
! grep -q '^PrivateNetwork=yes' "$dir/omninavd.service"
! grep -Eq '^SystemCallFilter=~.*@resources' "$dir/omninavd.service"
echo "units OK"
