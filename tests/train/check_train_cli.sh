#!/bin/sh
# ins train end to end on a toy dataset: outputs, refusals, and a run killed with SIGKILL
# then resumed ends with the same checkpoint bytes as a run that never stopped.
set -eu
ins=$1
here=$(dirname "$0")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 "$here/make_toy_dataset.py" "$tmp/data" 4

"$ins" train --data "$tmp/data" --preset tiny --steps 40 --checkpoint-every 10 --out "$tmp/a.safetensors" --json > "$tmp/a.json"
/usr/bin/python3 -c 'import json,sys; o=json.load(open(sys.argv[1])); assert o["step"] == 40 and o["steps_run"] == 40, o' "$tmp/a.json"
for f in a.safetensors a.csv a.png; do [ -s "$tmp/$f" ] || { echo "missing $f"; exit 1; }; done
[ "$(wc -l < "$tmp/a.csv")" = 41 ] || { echo "a.csv should have 40 rows"; exit 1; }
ls "$tmp/data/cache" | grep -q samples || { echo "no sample cache written"; exit 1; }

# resuming a checkpoint already at --steps runs nothing and reports no loss (it crashed once)
"$ins" train --data "$tmp/data" --steps 40 --resume --out "$tmp/a.safetensors" --json > "$tmp/a0.json"
/usr/bin/python3 -c 'import json,sys; o=json.load(open(sys.argv[1])); assert o["steps_run"] == 0 and o["loss"] is None and o["ranks"] == 1, o' "$tmp/a0.json"

# an existing output is not overwritten without --resume
before=$(cksum < "$tmp/a.safetensors")
set +e
"$ins" train --data "$tmp/data" --preset tiny --steps 40 --out "$tmp/a.safetensors" 2> "$tmp/err"; rc=$?
set -e
[ "$rc" = 2 ] && grep -q "exists" "$tmp/err" && [ "$(cksum < "$tmp/a.safetensors")" = "$before" ] || { echo "overwrote or wrong error: $rc $(cat "$tmp/err")"; exit 1; }
# resuming with another variant is refused
set +e
"$ins" train --data "$tmp/data" --preset tiny --variant snarf --steps 50 --resume --out "$tmp/a.safetensors" 2> "$tmp/err"; rc=$?
set -e
[ "$rc" = 2 ] && grep -q "snarf" "$tmp/err" || { echo "variant mismatch not refused: $rc"; exit 1; }

# killed at random moments, resumed each time: the same bytes at the end
"$ins" train --data "$tmp/data" --preset tiny --steps 40 --checkpoint-every 3 --out "$tmp/b.safetensors" &
pid=$!
for delay in 0.4 0.7 0.5; do
  sleep $delay
  kill -9 $pid 2>/dev/null || true
  wait $pid 2>/dev/null || true
  if [ -e "$tmp/b.safetensors" ]; then resume=--resume; else resume=; fi
  "$ins" train --data "$tmp/data" --preset tiny --steps 40 --checkpoint-every 3 --out "$tmp/b.safetensors" $resume &
  pid=$!
done
wait $pid
if ls "$tmp" | grep -q '\.tmp\.'; then echo "temporary files left behind:"; ls "$tmp"; exit 1; fi
cmp "$tmp/a.safetensors" "$tmp/b.safetensors" || { echo "resumed run differs from the uninterrupted one"; exit 1; }
[ "$(wc -l < "$tmp/b.csv")" = 41 ] || { echo "b.csv should have 40 rows"; cat "$tmp/b.csv"; exit 1; }
# the LBS network can start from the dataset's skin weights
"$ins" train --data "$tmp/data" --preset tiny --steps 3 --init-lbs-from-skin --progress --out "$tmp/s.safetensors" 2> "$tmp/err"
grep -q "LBS network fitted" "$tmp/err" || { echo "no skin-weight fit reported"; cat "$tmp/err"; exit 1; }

# training raises IoU: a few steps, then many more (resumed), on fresh evaluation points
"$ins" train --data "$tmp/data" --preset tiny --steps 5 --out "$tmp/c.safetensors"
"$ins" eval --model "$tmp/c.safetensors" --data "$tmp/data" --points 20000 --json > "$tmp/e1.json"
"$ins" train --data "$tmp/data" --preset tiny --steps 150 --resume --out "$tmp/c.safetensors"
"$ins" eval --model "$tmp/c.safetensors" --data "$tmp/data" --points 20000 --json > "$tmp/e2.json"
/usr/bin/python3 - "$tmp/e1.json" "$tmp/e2.json" "$tmp/c.csv" <<'PY'
import csv, json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for k in ("frames", "iou_bbox", "iou_surface", "no_root_fraction", "corr_error"):
    assert k in b, k
rows = list(csv.DictReader(open(sys.argv[3])))
first = sum(float(r["loss"]) for r in rows[:5]) / 5
last = sum(float(r["loss"]) for r in rows[-5:]) / 5
print("loss %.4f -> %.4f, iou_surface %.3f -> %.3f, iou_bbox %.3f -> %.3f" % (
    first, last, a["iou_surface"], b["iou_surface"], a["iou_bbox"], b["iou_bbox"]))
assert last < 0.8 * first, "loss did not fall"
assert b["iou_surface"] > a["iou_surface"] + 0.05 and b["iou_bbox"] > a["iou_bbox"], "IoU did not rise"
PY
# the canonical mesh of the trained model: closed, written as PLY and OBJ
"$ins" extract --model "$tmp/c.safetensors" --res 48 --data "$tmp/data" --out "$tmp/c.ply" --json > "$tmp/x.json"
"$ins" extract --model "$tmp/c.safetensors" --res 32 --out "$tmp/c.obj" > /dev/null
/usr/bin/python3 -c '
import json, sys
o = json.load(open(sys.argv[1]))
assert o["watertight"] is True and o["components"] == 1 and o["vertices"] > 100 and o["faces"] > 100, o
assert 0 < o["field_evaluations"] < 49 ** 3, o
' "$tmp/x.json"
[ -s "$tmp/c.ply" ] && [ -s "$tmp/c.obj" ] || { echo "extract wrote no mesh"; exit 1; }
# textured binary glTF: a UV atlas with a labelled checker; valid for the Khronos validator
"$ins" extract --model "$tmp/c.safetensors" --res 48 --data "$tmp/data" --texture checker --texture-size 256 \
  --out "$tmp/c.glb" --json > "$tmp/g.json"
/usr/bin/python3 -c '
import json, sys
o = json.load(open(sys.argv[1]))
assert o["watertight"] is True and o["components"] == 1, o
assert o["atlas"]["charts"] >= 1 and o["atlas"]["flipped_faces"] == 0 and 0 < o["atlas"]["used_fraction"] <= 1, o
assert o["texture_png"].endswith("c.texture.png") and o["texture_exr"].endswith("c.texture.exr"), o
' "$tmp/g.json"
[ -s "$tmp/c.texture.png" ] && [ -s "$tmp/c.texture.exr" ] || { echo "extract wrote no texture images"; exit 1; }
if [ -f "$here/../../tools/validator/node_modules/gltf-validator/package.json" ]; then
  node "$here/../../tools/validator/validate.js" "$tmp/c.glb"
else
  not_validated=1 # every other check still runs; the test then reports a skip
fi
# decimation keeps the surface closed and in one piece
"$ins" extract --model "$tmp/c.safetensors" --res 48 --data "$tmp/data" --decimate 300 --out "$tmp/d.ply" --json > "$tmp/d.json"
/usr/bin/python3 -c '
import json, sys
o, d = (json.load(open(p)) for p in sys.argv[1:3])
assert d["watertight"] is True and d["components"] == 1 and 250 <= d["vertices"] <= 350 < o["vertices"], (o, d)
' "$tmp/x.json" "$tmp/d.json"
"$ins" render --mesh "$tmp/c.glb" --out "$tmp/c.png" --size 128
[ -s "$tmp/c.png" ] || { echo "render wrote nothing"; exit 1; }
# user mistakes: one line, exit 2, nothing written
bad_extract() {
  set +e
  msg=$("$ins" extract --model "$tmp/c.safetensors" --res 32 "$@" 2>&1 >/dev/null); rc=$?
  set -e
  [ "$rc" = 2 ] && [ "$(printf '%s\n' "$msg" | wc -l)" = 1 ] || { echo "extract $*: exit $rc: $msg"; exit 1; }
  echo "ok: $msg"
}
bad_extract --texture plaid --out "$tmp/e.glb"
bad_extract --texture "transfer:$tmp/data" --out "$tmp/e.glb"   # the toy dataset has no texture
bad_extract --texture "transfer:$tmp/nowhere.glb" --out "$tmp/e.glb"
bad_extract --texture-size 7 --out "$tmp/e.glb"
bad_extract --decimate 5 --out "$tmp/e.glb"
bad_extract --out "$tmp/e.stl"
[ ! -e "$tmp/e.glb" ] && [ ! -e "$tmp/e.texture.png" ] || { echo "a failed extract left files"; exit 1; }
# ins demo: refuses an output directory that holds anything, and unknown options
"$ins" demo --help | grep -q quick
for args in "--out $tmp" "--fast"; do
  set +e
  msg=$("$ins" demo $args 2>&1 >/dev/null); rc=$?
  set -e
  [ "$rc" = 2 ] && [ "$(printf '%s\n' "$msg" | wc -l)" = 1 ] || { echo "demo $args: exit $rc: $msg"; exit 1; }
  echo "ok: $msg"
done
if [ -n "${not_validated:-}" ]; then
  echo "train cli: skipped: the glTF validator is not installed (scripts/install-deps.sh); every other check passed"
  exit 77
fi
echo "train cli: ok"
