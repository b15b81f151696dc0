#!/usr/bin/env bash
# Runs the Check suites under valgrind memcheck (docs/RELIABILITY.md):
#   scripts/valgrind.sh [BUILD_DIR] [SKIP_REGEX]
# BUILD_DIR (default build): a configured and built tree without sanitizers (valgrind and
# ASan do not mix). SKIP_REGEX (default: the suites too slow under valgrind, see below)
# names tests to leave out. Each suite runs in-process (CK_FORK=no, so valgrind sees the
# test code), with --error-exitcode and a full leak check: any invalid access, use of
# uninitialised memory or definite/indirect leak fails it. "Possibly lost" and "still
# reachable" blocks are OpenMP's and OpenBLAS's thread pools, alive until exit; not errors.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
# 10x-50x slower under valgrind: the gradient checks in double, the big training and
# marching-cubes sweeps, the suites that train or mesh whole characters, and the 60 hard-pose
# training steps of test_faults_numeric (438 s under valgrind, 4 s without), and test_pin
# (more than 12 minutes under valgrind).
skip=${2:-'^(test_layer_grads|test_query_grads|test_training|test_mesher_random|test_mesher_shapes|test_synth|test_atlas|test_atlas_bake|test_texprop|test_sample_frame|test_faults_numeric|test_pin)$'}
command -v valgrind >/dev/null || { echo "valgrind.sh: valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
[[ -f $build/CTestTestfile.cmake ]] || { echo "valgrind.sh: $build is not a configured build tree" >&2; exit 2; }

# The Check suites: ctest tests whose command is a test_* executable of the build.
mapfile -t tests < <(ctest --test-dir "$build" --show-only=json-v1 | /usr/bin/python3 -c '
import json, os, sys
for t in json.load(sys.stdin)["tests"]:
    cmd = t.get("command") or []
    if cmd and os.path.basename(cmd[0]).startswith("test_"):
        print(t["name"] + "\t" + cmd[0])')
export CK_FORK=no CK_DEFAULT_TIMEOUT=0 OMP_NUM_THREADS=2 OPENBLAS_NUM_THREADS=1
export INS_SHARED_DATA=${INS_SHARED_DATA:-$(cd .. && pwd)/shared/data}
failed=() ran=0
for entry in "${tests[@]}"; do
  name=${entry%%$'\t'*} exe=${entry#*$'\t'}
  if [[ $name =~ $skip ]]; then echo "skip  $name"; continue; fi
  log=$build/valgrind-$name.log
  start=$SECONDS
  if (cd "$build" && valgrind --tool=memcheck --error-exitcode=99 --leak-check=full \
        --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect \
        --track-origins=yes --log-file="$PWD/valgrind-$name.log" "$exe" >/dev/null 2>&1); then
    echo "ok    $name ($((SECONDS - start)) s)"
  else
    echo "FAIL  $name ($((SECONDS - start)) s): see $log"
    grep -m5 -E 'Invalid|uninitialised|definitely lost|indirectly lost|ERROR SUMMARY' "$log" | sed 's/^/      /' || true
    failed+=("$name")
  fi
  ran=$((ran + 1))
done
echo "valgrind: $ran suites, ${#failed[@]} failed${failed:+: ${failed[*]}}"
((${#failed[@]} == 0))
