#!/usr/bin/env bash
# Runs inside the HIL VM, chrooted into the host's userland, as root:
#
#   guest-run.sh BUILD_DIR
#
# Brings up vcan0, then runs every CTest test labelled hil_guest in BUILD_DIR. Writes the exit
# code to BUILD_DIR/hil/guest-exit-code (the host reads it) and returns it.
set -uo pipefail
build=$1
out=$build/hil
mkdir -p "$out"
rc=0
finish() { echo "$rc" >"$out/guest-exit-code"; sync; exit "$rc"; }

if ! { ip link add vcan0 type vcan && ip link set up vcan0; }; then
  echo "hil-guest: ERROR: cannot bring up vcan0" >&2
  rc=103
  finish
fi
echo "hil-guest: vcan0 up; video devices: $(ls /dev/video* 2>/dev/null | tr '\n' ' ')"
cd "$build" || { rc=104; finish; }
# One test at a time: the two emulated CPUs are slow, and CAN timing tests must not compete.
ctest -L hil_guest --no-tests=error --output-on-failure --timeout 300 \
  ${OMNINAV_HIL_CTEST_ARGS:-}
rc=$?
finish
