#!/bin/bash
# A rank killed mid-run (SIGKILL, from INS_TEST_KILL_RANK): the job ends with a non-zero
# exit and a message naming the rank, the last checkpoint is intact and loads, and resuming
# it on another rank count ends with the bits of an uninterrupted run.
# usage: check_mpi_faults.sh INS MAKE_TOY_DATASET
set -euo pipefail
ins=$1
make_toy=$2
. "$(dirname "$0")/mpi_env.sh" "$ins"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "mpi_faults: $*"; exit 1; }
/usr/bin/python3 "$make_toy" "$tmp/data" 3 >/dev/null
a=(train --data "$tmp/data" --preset tiny --steps 8 --checkpoint-every 2 --frame-points 3000)
"$ins" "${a[@]}" --out "$tmp/ref.safetensors" >/dev/null
# rank 1 dies after step 5: the checkpoint of step 4 stays
set +e
INS_TEST_KILL_RANK=1:5 ranks 2 "$ins" "${a[@]}" --out "$tmp/b.safetensors" >/dev/null 2>"$tmp/err"
rc=$?
set -e
[ $rc != 0 ] || fail "a killed rank: exit 0"
grep -q "rank 1" "$tmp/err" && grep -qi "signal 9\|killed" "$tmp/err" || fail "a killed rank: no message naming it: $(cat "$tmp/err")"
[ "$(cut -d, -f1 "$tmp/b.csv" | tail -1)" = 4 ] || fail "the log does not end at the last checkpoint (step 4): $(tail -2 "$tmp/b.csv")"
cp "$tmp/b.safetensors" "$tmp/probe.safetensors"
"$ins" extract --model "$tmp/probe.safetensors" --res 16 --out "$tmp/probe.ply" >/dev/null 2>"$tmp/err" ||
  fail "the checkpoint a killed rank left does not load: $(cat "$tmp/err")"
# rank 0 (the writer) dies after step 7, from the checkpoint of step 4; then 3 ranks finish it
INS_TEST_KILL_RANK=0:7 ranks 2 "$ins" "${a[@]}" --resume --out "$tmp/b.safetensors" >/dev/null 2>&1 && fail "rank 0 killed: exit 0"
ranks 3 "$ins" "${a[@]}" --resume --out "$tmp/b.safetensors" >/dev/null
cmp "$tmp/ref.safetensors" "$tmp/b.safetensors" || fail "resumed on 3 ranks: differs from the uninterrupted run"
cmp <(cut -d, -f1,2,3,5,7,8 "$tmp/ref.csv") <(cut -d, -f1,2,3,5,7,8 "$tmp/b.csv") || fail "resumed CSV log differs"
if ls "$tmp" | grep -q '\.tmp\.'; then fail "temporary files left: $(ls "$tmp")"; fi
echo "mpi_faults: killed ranks end the job with a message; the checkpoint stays; resumed on 3 ranks: the same bits"
