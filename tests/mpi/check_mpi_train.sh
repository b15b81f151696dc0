#!/bin/bash
# Data-parallel training (docs/SCALING.md): mpirun -np 2 and -np 3 against one process, for
# the tiny and small presets: the same checkpoint bytes and the same CSV log (but for its
# timing columns), across a resume under another rank count; the sample caches built by
# frame over the ranks are the bytes one process writes.
# usage: check_mpi_train.sh INS MAKE_TOY_DATASET
set -euo pipefail
ins=$1
make_toy=$2
. "$(dirname "$0")/mpi_env.sh" "$ins"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "mpi_train: $*"; exit 1; }
/usr/bin/python3 "$make_toy" "$tmp/data" 4 >/dev/null
pts=(--frame-points 3000) # small caches: the test is about the exchange, not sampling
same() { # same REF OUT: checkpoint bytes and the log's deterministic columns
  cmp "$1.safetensors" "$2.safetensors" || fail "$2.safetensors differs from $1.safetensors"
  cmp <(cut -d, -f1,2,3,5,7,8 "$1.csv") <(cut -d, -f1,2,3,5,7,8 "$2.csv") || fail "$2.csv differs from $1.csv"
}

# 3 ranks build the caches (frame i by rank i % 3), all before the first step; one process
# remakes them: the same bytes
ranks 3 "$ins" train --data "$tmp/data" --preset tiny --steps 1 "${pts[@]}" --out "$tmp/warm.safetensors" >/dev/null
[ "$(ls "$tmp/data/cache" | wc -l)" = 4 ] || fail "not 4 cache files: $(ls "$tmp/data/cache")"
(cd "$tmp/data/cache" && cksum *) > "$tmp/by_ranks"
rm -r "$tmp/data/cache"
"$ins" train --data "$tmp/data" --preset tiny --steps 1 "${pts[@]}" --out "$tmp/warm1.safetensors" >/dev/null
# (one process samples only the frames its first step draws)
(cd "$tmp/data/cache" && cksum *) > "$tmp/by_one"
[ -s "$tmp/by_one" ] || fail "one process wrote no cache file"
while read -r line; do
  grep -qxF "$line" "$tmp/by_ranks" || fail "cache $line of one process differs from the one 3 ranks built"
done < "$tmp/by_one"

for preset in tiny small; do
  steps=6
  [ $preset = small ] && steps=4
  a=(train --data "$tmp/data" --preset $preset --checkpoint-every 2 "${pts[@]}")
  "$ins" "${a[@]}" --steps $steps --out "$tmp/$preset-1.safetensors" --json > "$tmp/$preset-1.json"
  grep -q '"ranks": 1' "$tmp/$preset-1.json" || fail "one process: $(cat "$tmp/$preset-1.json")"
  for n in 2 3; do
    ranks $n "$ins" "${a[@]}" --steps $steps --out "$tmp/$preset-$n.safetensors" --json > "$tmp/$preset-$n.json"
    [ "$(wc -l < "$tmp/$preset-$n.json")" = 1 ] || fail "$n ranks: not one JSON report: $(cat "$tmp/$preset-$n.json")"
    grep -q "\"ranks\": $n" "$tmp/$preset-$n.json" || fail "$n ranks: $(cat "$tmp/$preset-$n.json")"
    same "$tmp/$preset-1" "$tmp/$preset-$n"
  done
  # half the steps on 2 ranks, the rest on 3 (tiny) or on one process (small)
  ranks 2 "$ins" "${a[@]}" --steps $((steps / 2)) --out "$tmp/$preset-r.safetensors" >/dev/null
  if [ $preset = tiny ]; then
    ranks 3 "$ins" "${a[@]}" --steps $steps --resume --out "$tmp/$preset-r.safetensors" >/dev/null
  else
    "$ins" "${a[@]}" --steps $steps --resume --out "$tmp/$preset-r.safetensors" >/dev/null
  fi
  same "$tmp/$preset-1" "$tmp/$preset-r"
  echo "mpi_train: $preset: 2 and 3 ranks, and a resume under another rank count, are the bits of one process"
done
# a command that does not split its work refuses several ranks (one line each, exit 2)
set +e
ranks 2 "$ins" extract --model "$tmp/tiny-1.safetensors" --res 16 --out "$tmp/x.ply" >/dev/null 2>"$tmp/err"
rc=$?
set -e
[ $rc != 0 ] && grep -q "runs as one process, not 2 MPI ranks" "$tmp/err" || fail "extract on 2 ranks: exit $rc: $(cat "$tmp/err")"
[ ! -e "$tmp/x.ply" ] || fail "extract on 2 ranks wrote its output"
