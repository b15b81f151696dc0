#!/bin/sh
# Issue 14's "with correctives on skirt/DQS data the mean error drops below a bound": an INS
# model trained (no skin prior) on the skirted, dual-quaternion-skinned character, where
# the PINs and the occupancy carry what four LBS influences cannot, exported as rig-glb over
# its walk. Bounds, from docs/RESULTS.md section 9 (the demo's model: 113 -> 3.2 mm on the
# kick, 123 -> 10 mm on a CMU clip; this test's model: about 53 -> 4.8 mm on the walk, 58 ->
# 24 mm on unseen poses): the correctives take the motion's mean error to at most a quarter
# of the rig alone's, and their projected weights lower it on poses they were not fitted on.
# Usage: check_rig_correctives.sh INS
set -eu
ins=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_rig_correctives: $*"; exit 1; }

"$ins" synth --character procedural --motion walk+random --frames 6 --deform dqs --cloth skirt --cells 48 \
  --out "$tmp/data" > /dev/null
"$ins" train --data "$tmp/data" --preset tiny --steps 40 --frame-points 2000 --out "$tmp/m.safetensors" \
  > /dev/null 2>&1
"$ins" extract --model "$tmp/m.safetensors" --res 48 --out "$tmp/c.glb" > /dev/null 2>&1
"$ins" export --model "$tmp/m.safetensors" --mesh "$tmp/c.glb" --data "$tmp/data" --motion walk --frames 24 \
  --format rig-glb --out "$tmp/rig.glb" --json > "$tmp/rig.json" 2> /dev/null

/usr/bin/python3 - "$tmp/rig.json" "$tmp/rig.glb" <<'PY' || fail "the correctives do not do what they should"
import json, struct, sys
r = json.load(open(sys.argv[1]))
m, u = r['error_mm']['motion'], r['error_mm']['unseen']
print('%d targets; walk: %.2f -> %.2f mm mean (max %.1f -> %.1f); unseen: %.2f -> %.2f mm mean'
      % (r['targets'], m['mean'], m['mean_corrected'], m['max'], m['max_corrected'], u['mean'], u['mean_corrected']))
ok = True
def check(c, what):
    global ok
    if not c:
        print(what); ok = False
check(1 <= r['targets'] <= 16, 'targets: %d' % r['targets'])
check(m['mean_corrected'] <= 0.25 * m['mean'], 'walk: the correctives leave more than a quarter of the error')
check(u['mean_corrected'] < u['mean'], 'unseen poses: the projected correctives do not help')
check(r['rig_error_mm']['mean'] == m['mean_corrected'], 'rig_error_mm is not the file as played')
data = open(sys.argv[2], 'rb').read()
n = struct.unpack_from('<I', data, 12)[0]
g = json.loads(data[20:20 + n])
prim = g['meshes'][0]['primitives'][0]
check(len(prim.get('targets', [])) == r['targets'], 'the file has %d morph targets' % len(prim.get('targets', [])))
paths = [c['target']['path'] for c in g['animations'][0]['channels']]
check('weights' in paths, 'no weights channel drives the correctives')
sys.exit(0 if ok else 1)
PY
