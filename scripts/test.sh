#!/usr/bin/env bash
# The project's test command, shared by developers and CI:
#   scripts/test.sh              Release build in build/, then every test
#   scripts/test.sh --sanitize   the same with AddressSanitizer + UBSan, in build-asan/
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build
cmake_args=()
case "${1:-}" in
  "") ;;
  --sanitize)
    build_dir=build-asan
    cmake_args=(-DINS_SANITIZE=ON)
    # Leaks fail the test; the first undefined behaviour stops it with a stack.
    export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
    export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
    ;;
  *)
    echo "usage: scripts/test.sh [--sanitize]" >&2
    exit 2
    ;;
esac

# Root on a fresh machine: bring in the packages (a no-op when they are there).
if ((EUID == 0)); then
  bash scripts/install-deps.sh
fi

cmake -S . -B "$build_dir" "${cmake_args[@]}"
cmake --build "$build_dir" -j2
# --output-on-failure: ctest alone hides what a failing Check test printed.
# --no-tests=error: a build that registered no test is a failure, not a pass.
ctest --test-dir "$build_dir" --output-on-failure --no-tests=error -j2
