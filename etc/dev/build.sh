#!/usr/bin/env bash
# Configures and builds omninav into ${OMNINAV_BUILD_DIR:-build}. Extra arguments go to cmake.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${OMNINAV_BUILD_DIR:-$top/build}
werror=OFF
if [ "${CI:-}" = "true" ] || [ "${OMNINAV_WERROR:-}" = "ON" ]; then werror=ON; fi
cmake -S "$top" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOMNINAV_WERROR=$werror "$@"
cmake --build "$build" -j "$(nproc)"
