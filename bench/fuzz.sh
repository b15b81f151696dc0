#!/usr/bin/env bash
# bench/fuzz.sh SECONDS [FUZZER...]: builds the libFuzzer harnesses (fuzz/) in build-fuzz
# with clang-14, ASan and UBSan if needed, makes their seed corpora with the project's own
# writers (fuzz/make_corpus, into build-fuzz/corpus), then runs each fuzzer (default: all)
# for SECONDS, one at a time at low priority. The corpus grows in build-fuzz/corpus/NAME;
# crashes land in build-fuzz/crashes/NAME; a summary line per fuzzer (runs, executions per
# second, coverage, crashes) goes to standard output and build-fuzz/fuzz-summary.txt.
set -euo pipefail
cd "$(dirname "$0")/.."

if (($# < 1)) || ! [[ $1 =~ ^[0-9]+$ ]]; then
  echo "usage: bench/fuzz.sh SECONDS [bvh|safetensors|dataset|gltf|mesh|png|jpeg|exr ...]" >&2
  exit 2
fi
seconds=$1
shift
fuzzers=("$@")
((${#fuzzers[@]})) || fuzzers=(bvh safetensors dataset gltf mesh png jpeg exr)
build=build-fuzz

if [[ ! -f $build/CMakeCache.txt ]]; then
  CC=clang-14 CXX=clang++-14 cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release \
    -DINS_FUZZ=ON -DINS_SANITIZE=ON >/dev/null
fi
nice cmake --build "$build" -j2 --target ins_fuzzers >/dev/null
rm -rf "$build/corpus-seeds"
"$build/fuzz/make_corpus" "$build/corpus-seeds" >/dev/null

# Leaks are reported by libFuzzer itself at exit (-detect_leaks=1 is its default).
export ASAN_OPTIONS="${ASAN_OPTIONS:-allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
summary=$build/fuzz-summary.txt
: > "$summary"
status=0
for name in "${fuzzers[@]}"; do
  exe=$build/fuzz/fuzz_$name
  [[ -x $exe ]] || { echo "fuzz.sh: no fuzzer $name" >&2; exit 2; }
  corpus=$build/corpus/$name crashes=$build/crashes/$name log=$build/fuzz-$name.log
  mkdir -p "$corpus" "$crashes"
  stamp=$build/.fuzz-start-$name
  touch "$stamp"
  # -rss_limit_mb: a reader asking for gigabytes for a small file is a finding too.
  set +e
  nice "$exe" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$crashes/" "$corpus" "$build/corpus-seeds/$name" \
    >"$log" 2>&1
  rc=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  speed=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo 0)
  found=$(find "$crashes" -type f -newer "$stamp" | wc -l) # this run's, not earlier ones
  line=$(printf '%-12s %5ss  %9s runs  %6s exec/s  cov %6s  corpus %5s  crashes %s  (exit %s)' \
    "$name" "$seconds" "$runs" "$speed" "$cov" "$(ls "$corpus" | wc -l)" "$found" "$rc")
  echo "$line" | tee -a "$summary"
  if ((rc != 0)); then
    status=1
    grep -m3 -E 'ERROR|SUMMARY|runtime error' "$log" | sed 's/^/    /' || true
  fi
done
exit $status
