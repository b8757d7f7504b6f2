#!/usr/bin/env bash
# Bounded libFuzzer run for CTest: run_fuzzer.sh FUZZER SECONDS SEED_FILE_OR_DIR...
# Seeds are copied into a fresh working corpus so the source tree is never written to.
set -euo pipefail
fuzzer=$1
seconds=$2
shift 2
work=$(mktemp -d /tmp/omninav-fuzz-XXXXXX)
trap 'rm -rf "$work"' EXIT
mkdir "$work/corpus"
for s in "$@"; do
  if [ -d "$s" ]; then cp "$s"/* "$work/corpus/" 2>/dev/null || true; else cp "$s" "$work/corpus/"; fi
done
cd "$work"
exec "$fuzzer" -max_total_time="$seconds" -seed=1 -rss_limit_mb=2048 -timeout=10 \
  -print_final_stats=1 "$work/corpus"
