#!/usr/bin/env bash
# The README's test command: installs what is missing, builds with warnings as errors, checks the
# formatting, and runs every test (labels unit, sim, hil, fuzz) with CTest.
# Run one label alone with:  etc/dev/test.sh -L hil
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${OMNINAV_BUILD_DIR:-$top/build}
"$top/etc/dev/install-deps.sh"
OMNINAV_WERROR=ON "$top/etc/dev/build.sh"
"$top/etc/dev/check-format.sh"
cd "$build"
# Tests labelled hil_guest need real kernel drivers: the hil test boots a VM and runs them inside.
ctest --output-on-failure --timeout 1800 -j "$(nproc)" -LE hil_guest "$@"
