#!/usr/bin/env bash
# The main job on an already built tree: main-job.sh BUILD_DIR OUT_DIR
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=$1
out=$2
mkdir -p "$out"
bench="$build/bin/omninav-bench"
world="$top/etc/worlds/apartment.json"
echo "== Rendering the default world's camera views into $out/render"
"$bench" render --world "$world" --pose 1.0,1.0,0.0 --out "$out/render"
echo "== Done. Pictures are in $out"
