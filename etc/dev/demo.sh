#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, and runs the main job in the
# simulator. What the main job is grows with the project (see README "The main job").
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${OMNINAV_BUILD_DIR:-$top/build}
out=${OMNINAV_OUT_DIR:-$top/out}
"$top/etc/dev/install-deps.sh"
"$top/etc/dev/build.sh"
exec "$top/etc/dev/main-job.sh" "$build" "$out"
