#!/usr/bin/env bash
# brushlab's one entry point for building, testing and running.
#
#   ./run.sh demo       install what is missing, build, run the demo
#   ./run.sh test       install what is missing, build, run every test
#   ./run.sh build      install what is missing, build
#   ./run.sh sanitize   every test under -fsanitize=address,undefined (build-asan/)
#   ./run.sh bench      Release build, then the benchmarks (build-release/)
#   ./run.sh setup      only install what is missing
#
# Environment: BUILD_DIR (default build), JOBS (default: number of cores),
# DEMO_OUT (default demo-output).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

command="${1:-}"
[ $# -gt 0 ] && shift
jobs="${JOBS:-$(nproc)}"

configure_and_build() {
  local dir="$1"; shift
  cmake -S . -B "$dir" "$@" >/dev/null
  cmake --build "$dir" -j "$jobs"
}

case "$command" in
  setup)
    tools/setup ;;
  build)
    tools/setup
    configure_and_build "${BUILD_DIR:-build}" -DCMAKE_BUILD_TYPE=RelWithDebInfo ;;
  test)
    tools/setup
    configure_and_build "${BUILD_DIR:-build}" -DCMAKE_BUILD_TYPE=RelWithDebInfo
    ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure -j "$jobs" "$@" ;;
  demo)
    tools/setup
    configure_and_build "${BUILD_DIR:-build}" -DCMAKE_BUILD_TYPE=RelWithDebInfo
    "${BUILD_DIR:-build}/cli/brushlab" demo --out "${DEMO_OUT:-demo-output}" "$@" ;;
  sanitize)
    tools/setup
    configure_and_build build-asan -DCMAKE_BUILD_TYPE=Debug -DBRUSHLAB_SANITIZE=ON
    ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
      ctest --test-dir build-asan --output-on-failure -j "$jobs" "$@" ;;
  bench)
    tools/setup
    configure_and_build build-release -DCMAKE_BUILD_TYPE=Release
    for b in build-release/bench/*_benchmark; do [ -x "$b" ] && "$b" "$@"; done ;;
  *)
    sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
    [ -z "$command" ] && exit 2
    echo "run.sh: unknown command '$command'" >&2
    exit 2 ;;
esac
