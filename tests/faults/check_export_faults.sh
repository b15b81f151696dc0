#!/bin/bash
# Export under SIGKILL at random moments (docs/RELIABILITY.md). For every format, exports are
# killed at times drawn uniformly over an uninterrupted run (and a little past it), half of
# them over an earlier export at the same PATH. After each kill PATH must be exactly what it
# was before (absent, or the earlier export byte for byte) or exactly the finished export
# (byte-identical to the uninterrupted one): never a partial or corrupt one. The only other
# things a kill may leave beside PATH are its temporaries (PATH.tmp-* folders, PATH.tmp.*
# files), which a killed process cannot remove.
# usage: check_export_faults.sh INS MAKE_EXPORT_FIXTURE [SEED]
set -euo pipefail
ins=$1
fixture=$2
seed=${3:-$RANDOM}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "export faults: seed $seed (rerun with it to repeat the kill times)"
"$fixture" "$tmp" >/dev/null
fail() { echo "export faults: $*"; exit 1; }
kills_per_format=6

# A tree's content as one line per file: name and checksum (empty for an absent PATH).
digest() { [ -e "$1" ] || return 0; (cd "$1" 2>/dev/null && find . -type f -print0 | sort -z | xargs -0 cksum) || cksum < "$1"; }

n_killed=0
for format in anim-glb glb-seq vat ply; do
  ext=
  [ $format = anim-glb ] && ext=.glb
  extra=()
  [ $format = glb-seq ] && extra=(--draco)
  args=(export --model "$tmp/model.safetensors" --mesh "$tmp/canonical.glb" --motion random
        --format $format "${extra[@]}")
  work=$tmp/$format
  mkdir "$work"
  "$ins" "${args[@]}" --frames 150 --out "$work/ref$ext" >/dev/null
  "$ins" "${args[@]}" --frames 3 --seed 7 --out "$work/earlier$ext" >/dev/null
  t0=$(date +%s.%N)
  "$ins" "${args[@]}" --frames 150 --out "$work/timed$ext" >/dev/null
  run=$(printf '%.3f' "$(echo "$(date +%s.%N) - $t0" | bc)")
  finished=$(digest "$work/ref$ext")
  [ "$(digest "$work/timed$ext")" = "$finished" ] || fail "$format: two runs of one export differ"
  earlier=$(digest "$work/earlier$ext")
  [ -n "$finished" ] && [ -n "$earlier" ] || fail "$format: the reference exports are empty"
  kills=$(/usr/bin/python3 -c '
import random, sys
r = random.Random(sys.argv[1]); t = float(sys.argv[2])
print(" ".join("%.3f" % r.uniform(0.0, 1.1 * t) for _ in range(int(sys.argv[3]))))' \
    "$seed-$format" "$run" $kills_per_format)
  i=0
  for delay in $kills; do
    i=$((i + 1))
    dir=$work/k$i
    mkdir "$dir"
    out=$dir/out$ext
    before=
    if ((i % 2 == 0)); then # over an earlier export
      cp -r "$work/earlier$ext" "$out"
      before=$earlier
    fi
    "$ins" "${args[@]}" --frames 150 --out "$out" >/dev/null 2>&1 &
    pid=$!
    sleep "$delay"
    if kill -9 $pid 2>/dev/null; then n_killed=$((n_killed + 1)); fi
    wait $pid 2>/dev/null || true
    after=$(digest "$out")
    if [ "$after" = "$before" ]; then state="as before"
    elif [ "$after" = "$finished" ]; then state="finished"
    else fail "$format: killed after ${delay}s, $out is neither what it was nor the finished export"
    fi
    # nothing else beside PATH but the kill's temporaries
    others=$(ls -A "$dir" | grep -v -x "out$ext" | grep -v "^out$ext\.tmp[-.]" || true)
    [ -z "$others" ] || fail "$format: a kill left $others beside $out"
    echo "export faults: $format killed after ${delay}s of ${run}s: PATH $state"
  done
done
total=$((4 * kills_per_format))
# most kill times fall inside a run; on a very loaded machine a few may come too late
[ $n_killed -ge $((total / 2)) ] || fail "only $n_killed of $total exports were still going when killed"
echo "export faults: $n_killed of $total exports killed mid-run, every PATH intact"
