#!/bin/sh
# ins train --skin-joints / --drop-joints on a toy dataset whose skeleton has a weightless
# leaf joint: trained with it left out (by name and by `auto`), model-info and eval read the
# model, rig-glb keeps the joint in its skin (JOINTS_0 indexes the whole skeleton, never
# with weight on it), and the user errors exit 2 with one line.
set -eu
ins=$1
here=$(dirname "$0")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_skin_joints: $*"; exit 1; }
py=/usr/bin/python3
"$py" "$here/make_toy_dataset.py" "$tmp/data" 3 helper

"$ins" train --help | grep -q -- '--skin-joints' || fail "train --help does not describe --skin-joints"
"$ins" train --help | grep -q -- '--drop-joints' || fail "train --help does not describe --drop-joints"

# by name, and by auto (the dataset's rest skin weights give the helper nothing)
"$ins" train --data "$tmp/data" --preset tiny --steps 4 --drop-joints helper --init-lbs-from-skin \
  --out "$tmp/named.safetensors" --json > "$tmp/named.json"
"$ins" train --data "$tmp/data" --preset tiny --steps 4 --skin-joints auto --progress \
  --out "$tmp/auto.safetensors" --json > "$tmp/auto.json" 2> "$tmp/auto.err"
grep -q "left out: helper" "$tmp/auto.err" || fail "auto does not say what it left out: $(cat "$tmp/auto.err")"
"$ins" train --data "$tmp/data" --preset tiny --steps 2 --out "$tmp/all.safetensors" --json > "$tmp/all.json"
for m in named auto all; do "$ins" model-info --model "$tmp/$m.safetensors" --json > "$tmp/$m.info"; done
"$ins" model-info --model "$tmp/named.safetensors" | grep -q "2 skinning joints" || fail "model-info text"
"$ins" eval --model "$tmp/named.safetensors" --data "$tmp/data" --points 2000 --json > "$tmp/eval.json"
"$py" - "$tmp" <<'PY' || fail "train/model-info/eval JSON wrong"
import json, os, sys
t = sys.argv[1]
load = lambda n: json.load(open(os.path.join(t, n)))
for m in ("named", "auto"):
    tr, info = load(m + ".json"), load(m + ".info")
    assert tr["skin_joints"] == 2 and tr["step"] == 4, (m, tr)
    assert info["bones"] == 3 and info["skin_joints"] == 2 and info["left_out_joints"] == [2], (m, info)
    assert info["params"]["lbs"] > 0, info
tr, info = load("all.json"), load("all.info")
assert tr["skin_joints"] == 3 and info["skin_joints"] == 3 and info["left_out_joints"] == [], (tr, info)
# one LBS output fewer: the last layer loses a row of weights and its bias and gain
assert load("all.info")["params"]["lbs"] - load("named.info")["params"]["lbs"] == 16 + 2, (info, load("named.info"))
e = load("eval.json")
assert e["frames"] == [0, 1, 2] and 0 <= e["iou_bbox"] <= 1 and 0 <= e["no_root_fraction"] <= 1, e
PY

# without rest skin weights auto has nothing to go by: every joint stays
cp -r "$tmp/data" "$tmp/noskin"
rm "$tmp/noskin/rest/skin.safetensors"
"$ins" train --data "$tmp/noskin" --preset tiny --steps 1 --skin-joints auto --out "$tmp/noskin.safetensors" --json > "$tmp/noskin.json"
"$py" -c 'import json,sys; o=json.load(open(sys.argv[1])); assert o["skin_joints"] == 3, o' "$tmp/noskin.json" ||
  fail "auto without skin weights left a joint out"

# rig-glb: the helper is a joint of the skin and of the motion, with no weight
"$ins" export --model "$tmp/named.safetensors" --mesh "$tmp/data/rest/mesh.ply" --format rig-glb --motion data \
  --data "$tmp/data" --correctives 0 --out "$tmp/rig.glb" --json > "$tmp/rig.json"
"$py" - "$tmp/rig.glb" "$tmp/rig.json" <<'PY' || fail "rig-glb does not keep the left-out joint"
import json, struct, sys
data = open(sys.argv[1], 'rb').read()
n = struct.unpack_from('<I', data, 12)[0]
g = json.loads(data[20:20 + n])
binary = data[20 + n + 8:]
assert json.load(open(sys.argv[2]))['joints'] == 3
skin = g['skins'][0]
assert len(skin['joints']) == 3, skin
names = [g['nodes'][j].get('name') for j in skin['joints']]
assert names == ['root', 'top', 'helper'], names
prim = g['meshes'][0]['primitives'][0]
def read(acc_index, fmt, width):
    acc = g['accessors'][acc_index]
    view = g['bufferViews'][acc['bufferView']]
    size = struct.calcsize('<' + fmt)
    stride = view.get('byteStride', size * width)
    off = view.get('byteOffset', 0) + acc.get('byteOffset', 0)
    return [struct.unpack_from('<%d%s' % (width, fmt), binary, off + i * stride) for i in range(acc['count'])]
jfmt = {5121: 'B', 5123: 'H'}[g['accessors'][prim['attributes']['JOINTS_0']]['componentType']]
joints = read(prim['attributes']['JOINTS_0'], jfmt, 4)
weights = read(prim['attributes']['WEIGHTS_0'], 'f', 4)
assert max(max(j) for j in joints) <= 2
# the LBS network gives it exactly 0; rig-glb's fit of the 4 weights over poses may leave a
# slot on it with a weight of rounding size (with 3 joints a slot can be spare), never more
on_helper = max((w for js, ws in zip(joints, weights) for j, w in zip(js, ws) if j == 2), default=0.0)
assert on_helper < 1e-4, 'weight on the left-out joint: %g' % on_helper
assert any(w > 0 for js, ws in zip(joints, weights) for j, w in zip(js, ws) if j == 1), 'no weight on top'
assert len([c for c in g['animations'][0]['channels'] if c['target']['path'] == 'rotation']) == 3
PY

# ins dataset from that rig as the motion (a glTF skin with no weight on the helper): the
# dataset lists the helper as weightless, and auto leaves it out without any skin weights
# (--no-check: the toy's joints stand off its thin mesh, which the check's rule refuses)
"$ins" export --model "$tmp/named.safetensors" --mesh "$tmp/data/rest/mesh.ply" --format ply --motion data \
  --data "$tmp/data" --out "$tmp/frames" > /dev/null 2>&1
"$ins" dataset --meshes "$tmp/frames" --motion "$tmp/rig.glb" --frames 0-2 --no-check --out "$tmp/from-rig" > /dev/null
[ ! -e "$tmp/from-rig/rest/skin.safetensors" ] || fail "ins dataset wrote skin weights"
"$ins" train --data "$tmp/from-rig" --preset tiny --steps 1 --skin-joints auto --out "$tmp/from-rig.safetensors" \
  --json > "$tmp/from-rig.json" 2> /dev/null
"$py" - "$tmp/from-rig" "$tmp/from-rig.json" <<'PY' || fail "a glTF motion's weightless joint is not left out by auto"
import json, os, sys
sk = json.load(open(os.path.join(sys.argv[1], 'dataset.json')))['skeleton']
assert sk.get('weightless') == ['helper'], sk.get('weightless')
assert json.load(open(sys.argv[2]))['skin_joints'] == 2
PY

# user errors: exit 2, one line, no model written
expect_usage() {
  what=$1
  shift
  rm -f "$tmp/bad.safetensors"
  if "$ins" train --data "$tmp/data" --preset tiny --steps 1 "$@" --out "$tmp/bad.safetensors" > /dev/null 2> "$tmp/err"; then
    fail "accepted: $*"
  else rc=$?; fi
  [ "$rc" = 2 ] || fail "exit $rc, not 2: $*: $(cat "$tmp/err")"
  [ "$(wc -l < "$tmp/err")" = 1 ] || fail "not one line: $*: $(cat "$tmp/err")"
  grep -q -- "$what" "$tmp/err" || fail "$*: the message does not say '$what': $(cat "$tmp/err")"
  [ ! -e "$tmp/bad.safetensors" ] || fail "a model was written: $*"
}
expect_usage "'nope' is not a joint" --drop-joints nope
expect_usage "'nope' is not a joint" --skin-joints root,nope
expect_usage "root" --drop-joints root
expect_usage "root" --skin-joints top,helper
expect_usage "no skinning joint" --skin-joints root --drop-joints root
expect_usage "empty joint name" --skin-joints root,,top
for args in "--model $tmp/named.safetensors --preset tiny" "--model $tmp/nowhere.safetensors"; do
  set +e
  msg=$("$ins" model-info $args 2>&1 >/dev/null); rc=$?
  set -e
  [ "$rc" = 2 ] && [ "$(printf '%s\n' "$msg" | wc -l)" = 1 ] || fail "model-info $args: exit $rc: $msg"
done
set +e
"$ins" train --data "$tmp/data" --steps 6 --resume --drop-joints helper --out "$tmp/named.safetensors" 2> "$tmp/err"
rc=$?
set -e
[ "$rc" = 2 ] && grep -q "fixed when a model is created" "$tmp/err" || fail "--drop-joints on --resume: $rc $(cat "$tmp/err")"
# resuming keeps the checkpoint's set
"$ins" train --data "$tmp/data" --steps 6 --resume --out "$tmp/named.safetensors" --json > "$tmp/resumed.json"
"$py" -c 'import json,sys; o=json.load(open(sys.argv[1])); assert o["skin_joints"] == 2 and o["step"] == 6, o' "$tmp/resumed.json" ||
  fail "resume lost the skinning joints"
echo "skin joints: ok"
