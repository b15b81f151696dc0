#!/bin/bash
# Frame-parallel export and snarf-extract (docs/SCALING.md): every export format and the
# per-frame baseline's folder on 2 and 3 ranks are the bytes one process writes, frames
# whose repose fails in places (a vertex keeps the frame before's position) included.
# usage: check_mpi_export.sh INS MAKE_EXPORT_FIXTURE MAKE_TOY_DATASET
set -euo pipefail
ins=$1
fixture=$2
make_toy=$3
. "$(dirname "$0")/mpi_env.sh" "$ins"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "mpi_export: $*"; exit 1; }
"$fixture" "$tmp"
"$ins" synth --motion squat --frames 5 --cells 32 --out "$tmp/ds" >/dev/null
# frames 1, 2 and 4: one bone thrown far away, so some vertices fail and keep the frame before's
/usr/bin/python3 - "$tmp/ds/poses.safetensors" <<'PY'
import json, struct, sys
p = sys.argv[1]
b = bytearray(open(p, 'rb').read())
n = struct.unpack('<Q', b[:8])[0]
h = json.loads(b[8:8 + n])
J = h['bones']['shape'][1]
start = 8 + n + h['bones']['data_offsets'][0]
for f in (1, 2, 4):
    o = start + 4 * (f * J * 12 + 12 + 3)  # bone 1, t_x
    b[o:o + 4] = struct.pack('<f', 1e35)
open(p, 'wb').write(bytes(b))
PY
same() { if [ -d "$1" ]; then diff -r "$1" "$2" >/dev/null; else cmp -s "$1" "$2"; fi || fail "$2 differs from $1"; }
for f in anim-glb glb-seq vat ply; do
  ext=""
  [ $f = anim-glb ] && ext=.glb
  e=(export --model "$tmp/model.safetensors" --mesh "$tmp/canonical.glb" --motion data --data "$tmp/ds" --format $f)
  "$ins" "${e[@]}" --out "$tmp/$f-1$ext" --json > "$tmp/$f-1.json" 2>/dev/null
  grep -q '"failed_vertices": 0' "$tmp/$f-1.json" && fail "$f: no failed vertices to carry over: $(cat "$tmp/$f-1.json")"
  for n in 2 3; do
    ranks $n "$ins" "${e[@]}" --out "$tmp/$f-$n$ext" --json > "$tmp/$f-$n.json" 2>/dev/null
    same "$tmp/$f-1$ext" "$tmp/$f-$n$ext"
    # the one report: the same but for its timings
    cmp <(sed 's/"seconds[^,]*,//g' "$tmp/$f-1.json") <(sed 's/"seconds[^,]*,//g' "$tmp/$f-$n.json") ||
      fail "$f on $n ranks: report $(cat "$tmp/$f-$n.json"), one process $(cat "$tmp/$f-1.json")"
  done
  ls "$tmp" | grep -q 'tmp-' && fail "$f: a temporary folder was left: $(ls "$tmp")"
done
echo "mpi_export: every format on 2 and 3 ranks: the bytes of one process"

# snarf-extract: a model with a surface (a short training), meshed frame by frame
/usr/bin/python3 "$make_toy" "$tmp/toy" 3 >/dev/null
ranks 2 "$ins" train --data "$tmp/toy" --preset tiny --steps 60 --frame-points 3000 --out "$tmp/toy.safetensors" >/dev/null
s=(snarf-extract --model "$tmp/toy.safetensors" --motion data --data "$tmp/toy" --res 16)
"$ins" "${s[@]}" --out "$tmp/seq-1" --json > "$tmp/seq-1.json"
[ "$(ls "$tmp/seq-1" | wc -l)" -ge 2 ] || fail "snarf-extract: fewer than 2 frames with a surface: $(cat "$tmp/seq-1.json")"
for n in 2 3; do
  ranks $n "$ins" "${s[@]}" --out "$tmp/seq-$n" --json > "$tmp/seq-$n.json"
  same "$tmp/seq-1" "$tmp/seq-$n"
  cmp <(sed 's/"seconds[^,]*,//g' "$tmp/seq-1.json") <(sed 's/"seconds[^,]*,//g' "$tmp/seq-$n.json") ||
    fail "snarf-extract on $n ranks: report $(cat "$tmp/seq-$n.json")"
done
echo "mpi_export: snarf-extract on 2 and 3 ranks: the files of one process"
