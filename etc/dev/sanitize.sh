#!/usr/bin/env bash
# Sanitizer runs: builds the tree with AddressSanitizer+UBSan into build-asan and runs every unit
# test there, then with ThreadSanitizer into build-tsan and runs the tests of the threaded parts.
# Any report fails the run (halt_on_error / abort_on_error; UBSan without recovery).
#   etc/dev/sanitize.sh            both
#   etc/dev/sanitize.sh asan|tsan  one
# Times of each stage are printed so CI budgets can be checked (README "Sanitizers").
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
which=${1:-both}
jobs=$(nproc)

stage() {  # stage NAME SANITIZER BUILD_DIR CTEST_ARGS...
  local name=$1 san=$2 dir=$3
  shift 3
  local t0=$SECONDS
  echo "== $name: configure + build into $dir"
  cmake -S "$top" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOMNINAV_WERROR=ON \
    -DOMNINAV_SANITIZE="$san" >/dev/null
  cmake --build "$dir" -j "$jobs"
  local t1=$SECONDS
  echo "== $name: tests ($*)"
  (cd "$dir" && ctest --output-on-failure --timeout 1800 -j "$jobs" "$@")
  echo "== $name: build $((t1 - t0)) s, tests $((SECONDS - t1)) s"
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# TSan: second_deadlock_stack for lock-order reports; the lock-free mailboxes use atomics only.
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}

if [ "$which" = both ] || [ "$which" = asan ]; then
  stage "ASan+UBSan" address "${OMNINAV_ASAN_BUILD_DIR:-$top/build-asan}" -L unit
fi
if [ "$which" = both ] || [ "$which" = tsan ]; then
  # The threaded parts: the mailboxes and queues (drivers/base), the in-process CAN bus, and the
  # daemon (runtime threads, command server). The rest is single-threaded by design.
  stage "TSan" thread "${OMNINAV_TSAN_BUILD_DIR:-$top/build-tsan}" -L unit \
    -R "${OMNINAV_TSAN_TESTS:-base|latest|triple|queue|in_process|can_bus|daemon|runtime|server|control|notify}"
fi
