#!/usr/bin/env bash
# Sanitizer runs, each in its own build tree so they never disturb build/:
#   ASan+UBSan (build-asan): the whole tree, then every test except hil, hil_guest, fuzz, bench.
#   TSan (build-tsan): only the threaded parts and their tests (CAN bus, CiA 402 master, the
#     daemon's runtime threads and command server, the daemon tests; drivers/base mailboxes).
# Any report fails the run (abort/halt on the first error; UBSan without recovery).
#   etc/dev/sanitize.sh            both
#   etc/dev/sanitize.sh asan|tsan  one
# Build flags: -O1 -g -fno-omit-frame-pointer (cmake/OmninavWarnings.cmake adds the sanitizer
# flags for OMNINAV_SANITIZE). Builds go through ccache (CCACHE_BASEDIR=/work by default, so
# worktrees share hits) under `nice -n 10` with OMNINAV_SANITIZE_JOBS (default 2) jobs: the
# 2-core machine is shared. Times of each stage are printed (README "Sanitizers").
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
which=${1:-both}
jobs=${OMNINAV_SANITIZE_JOBS:-2}
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-/work}

# The TSan targets: tests of drivers/base, drivers/can, drivers/motor and daemon/ (runtime,
# server, services, robot mode's CAN and stereo threads), the simulated frame source (a capture
# thread on the sim clock), plus the executables the daemon tests start. The rest is
# single-threaded.
tsan_tests=(test_base test_can test_motor test_daemon_config test_daemon_protocol
  test_command_server test_omninavd test_services_observation test_services_localize
  test_services_route_planner test_services_node_storage test_daemon_navigation test_robot_drive
  test_robot_stereo test_sim_frame_source)
tsan_targets=("${tsan_tests[@]}" omninavd omninav)

stage() {  # stage NAME SANITIZER BUILD_DIR "BUILD_TARGETS" CTEST_ARGS...
  local name=$1 san=$2 dir=$3 targets=$4
  shift 4
  local t0=$SECONDS launcher=()
  if command -v ccache >/dev/null; then
    launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  fi
  echo "== $name: configure + build into $dir"
  # RelWithDebInfo with -O1: sanitizer reports stay readable and the tests keep their speed.
  cmake -S "$top" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOMNINAV_WERROR=ON \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g -DNDEBUG" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g -DNDEBUG" \
    "${launcher[@]}" -DOMNINAV_SANITIZE="$san" >/dev/null
  # shellcheck disable=SC2086 # targets is a word list ("" builds everything)
  nice -n 10 cmake --build "$dir" -j "$jobs" ${targets:+--target $targets}
  local t1=$SECONDS
  echo "== $name: build $((t1 - t0)) s wall; CPU (user sys) of finished children so far: $(cpu)"
  echo "== $name: tests ($*)"
  (cd "$dir" && nice -n 10 ctest --output-on-failure --timeout 1800 -j "$jobs" "$@")
  echo "== $name: build $((t1 - t0)) s, tests $((SECONDS - t1)) s wall; CPU (user sys) so far: $(cpu)"
}

# Cumulative user and system CPU seconds of this script's finished children (the builds and
# tests), from the kernel (cutime, cstime of /proc/PID/stat): `times` inside $(...) would only
# see the subshell's own children.
cpu() {
  local f
  read -ra f </proc/$$/stat
  echo "$((f[15] / $(getconf CLK_TCK))) $((f[16] / $(getconf CLK_TCK))) s"
}

supp=$top/etc/dev
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp}
# TSan: second_deadlock_stack for lock-order reports; the lock-free mailboxes use atomics only.
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp}

if [ "$which" = both ] || [ "$which" = asan ]; then
  stage "ASan+UBSan" address "${OMNINAV_ASAN_BUILD_DIR:-$top/build-asan}" "" \
    -LE 'hil|hil_guest|fuzz|bench'
fi
if [ "$which" = both ] || [ "$which" = tsan ]; then
  tsan_re="^($(IFS='|'; echo "${tsan_tests[*]}"))\$"
  stage "TSan" thread "${OMNINAV_TSAN_BUILD_DIR:-$top/build-tsan}" "${tsan_targets[*]}" \
    -R "${OMNINAV_TSAN_TESTS:-$tsan_re}"
fi
