#!/bin/bash
# Training under process and disk faults (docs/RELIABILITY.md):
#  1. killed with SIGKILL at several random moments, resumed each time: every checkpoint left
#     behind loads (never partial or corrupt), and the end is bit-identical to a run that
#     never stopped (checkpoint, and the CSV log but for its timing columns);
#  2. a full disk (a file-size limit, `ulimit -f`, with SIGXFSZ ignored so writes fail with
#     EFBIG as on a full disk): a one-line error naming the file, a non-zero exit, the
#     previous checkpoint intact, no temporary files left, and a resume from it works.
# usage: check_train_faults.sh INS MAKE_TOY_DATASET [SEED]
set -euo pipefail
ins=$1
make_toy=$2
seed=${3:-$RANDOM}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "faults: seed $seed (rerun with it to repeat the kill times)"
/usr/bin/python3 "$make_toy" "$tmp/data" 3
steps=24
args=(train --data "$tmp/data" --preset tiny --steps $steps --checkpoint-every 2)

# the reference (it also makes the sample cache), then a timed run like the killed ones
"$ins" "${args[@]}" --out "$tmp/ref.safetensors" >/dev/null
t0=$(date +%s.%N)
"$ins" "${args[@]}" --out "$tmp/timed.safetensors" >/dev/null
run=$(echo "$(date +%s.%N) - $t0" | bc)
echo "faults: an uninterrupted run takes ${run}s"

# kill times from the seed, each 15-35% of a run: past the start-up (a few steps in, so most
# leave a checkpoint) and short enough that the seven resumed runs, each picking up from the
# last checkpoint, mostly land while the run is still going (with 5-45% the later resumes
# could finish before their kill on a fast, idle machine)
kills=$(/usr/bin/python3 -c '
import random, sys
r = random.Random(int(sys.argv[1])); t = float(sys.argv[2])
print(" ".join("%.3f" % r.uniform(0.15 * t, 0.35 * t) for _ in range(7)))' "$seed" "$run")
out=$tmp/b.safetensors
n_killed=0
for delay in $kills; do
  resume=()
  [ -e "$out" ] && resume=(--resume)
  "$ins" "${args[@]}" --out "$out" "${resume[@]}" >/dev/null 2>"$tmp/err" &
  pid=$!
  sleep "$delay"
  if kill -9 $pid 2>/dev/null; then n_killed=$((n_killed + 1)); fi
  wait $pid 2>/dev/null || true
  if [ -e "$out" ]; then
    # what a kill leaves must load (CRC, shapes, finite values): extract reads it whole.
    # (Training reads only its own seed's cache files; eval keeps its own.)
    cp "$out" "$tmp/probe.safetensors"
    "$ins" extract --model "$tmp/probe.safetensors" --res 16 --out "$tmp/probe.ply" >/dev/null 2>"$tmp/err" ||
      { echo "faults: the checkpoint left by a kill after ${delay}s does not load: $(cat "$tmp/err")"; exit 1; }
    rm -f "$tmp"/probe.*
  fi
  echo "faults: killed after ${delay}s: checkpoint $( [ -e "$out" ] && echo "loads" || echo "not written yet")"
done
resume=()
[ -e "$out" ] && resume=(--resume)
"$ins" "${args[@]}" --out "$out" "${resume[@]}" >/dev/null
cmp "$tmp/ref.safetensors" "$out" || { echo "faults: resumed run differs from the uninterrupted one"; exit 1; }
# the log's deterministic columns (step, loss, grad_norm, no_root_fraction; not the timings)
cmp <(cut -d, -f1,2,3,5 "$tmp/ref.csv") <(cut -d, -f1,2,3,5 "${out%.safetensors}.csv") ||
  { echo "faults: resumed CSV log differs"; exit 1; }
if ls "$tmp" | grep -q '\.tmp\.'; then echo "faults: temporary files left after the final run:"; ls "$tmp"; exit 1; fi
[ $n_killed -ge 3 ] || { echo "faults: only $n_killed of the runs were still going when killed"; exit 1; }
echo "faults: $n_killed kills, resumed: bit-identical to the uninterrupted run"

# full disk: a limit below the checkpoint's size
cp "$tmp/ref.safetensors" "$tmp/c.safetensors"
cp "$tmp/ref.csv" "$tmp/c.csv"
cp "$tmp/ref.png" "$tmp/c.png"
sum_before=$(cksum < "$tmp/c.safetensors")
size=$(stat -c %s "$tmp/c.safetensors")
set +e
( trap '' XFSZ; ulimit -f $((size / 1024 / 2)); exec "$ins" train --data "$tmp/data" --steps $((steps + 2)) \
    --checkpoint-every 2 --resume --out "$tmp/c.safetensors" ) 2>"$tmp/err"
rc=$?
set -e
lines=$(wc -l < "$tmp/err")
if [ $rc = 0 ] || [ "$lines" != 1 ] || ! grep -q "c\.\(safetensors\|csv\|png\)" "$tmp/err" ||
   ! grep -qi "too large\|no space\|cannot write" "$tmp/err"; then
  echo "faults: full disk: exit $rc, stderr:"; cat "$tmp/err"; exit 1
fi
[ "$(cksum < "$tmp/c.safetensors")" = "$sum_before" ] || { echo "faults: full disk changed the previous checkpoint"; exit 1; }
# The log and plot are written before the checkpoint, so they may hold the steps whose
# checkpoint failed; a resume reads the log only up to the checkpoint's step. Its rows up
# to there must be as they were.
cmp <(head -n $((steps + 1)) "$tmp/ref.csv") <(head -n $((steps + 1)) "$tmp/c.csv") ||
  { echo "faults: full disk changed the log's rows up to the checkpoint"; exit 1; }
if ls "$tmp" | grep -q '^c\..*\.tmp\.'; then echo "faults: full disk left temporary files:"; ls "$tmp"; exit 1; fi
"$ins" extract --model "$tmp/c.safetensors" --res 16 --out "$tmp/c.ply" >/dev/null
# with room again, the run resumes from the intact checkpoint
"$ins" train --data "$tmp/data" --steps $((steps + 2)) --checkpoint-every 2 --resume --out "$tmp/c.safetensors" >/dev/null
[ "$(wc -l < "$tmp/c.csv")" = $((steps + 3)) ] || { echo "faults: resumed log has $(wc -l < "$tmp/c.csv") lines"; exit 1; }
echo "faults: full disk (exit $rc): $(cat "$tmp/err")"
echo "faults: ok"
