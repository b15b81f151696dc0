#!/bin/sh
# ins export --format rig-glb from the command line: the rig's glTF structure as an engine
# reads it (skin, joints, animation length, correctives), the JSON's errors against the INS
# repose, user errors (exit 2, one line, nothing written), the viewer, and the Khronos
# validator (0 errors, 0 warnings) when installed.
# Usage: check_rig.sh INS MAKE_EXPORT_FIXTURE [VALIDATOR_DIR]
set -eu
ins=$1
fixture=$2
validator=${3:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$fixture" "$tmp"
m="$tmp/model.safetensors"
mesh="$tmp/canonical.glb"
fail() { echo "check_rig: $*"; exit 1; }

"$ins" export --help | grep -q 'rig-glb' || fail "--help does not describe rig-glb"

# A motion, no correctives: frames, joints, per-frame errors in the JSON.
"$ins" export --model "$m" --mesh "$mesh" --format rig-glb --motion kick --frames 48 --fps 24 --correctives 0 \
  --out "$tmp/kick.glb" --json > "$tmp/kick.json"
# A motion with correctives fitted to a tight bound; the bind pose alone.
"$ins" export --model "$m" --mesh "$mesh" --format rig-glb --motion walk --frames 30 --correctives 8 \
  --corrective-bound 0.05 --out "$tmp/walk.glb" --json > "$tmp/walk.json"
"$ins" export --model "$m" --mesh "$mesh" --format rig-glb --out "$tmp/rest.glb" --json > "$tmp/rest.json"

/usr/bin/python3 - "$tmp" <<'PY' || fail "rig-glb: structure or JSON wrong"
import json, struct, sys, os
tmp = sys.argv[1]
def gltf(name):
    data = open(os.path.join(tmp, name), 'rb').read()
    n = struct.unpack_from('<I', data, 12)[0]
    return json.loads(data[20:20 + n])
def check(c, what):
    if not c:
        print(what); sys.exit(1)
kick, walk, rest = (json.load(open(os.path.join(tmp, n + '.json'))) for n in ('kick', 'walk', 'rest'))
check(kick['frames'] == 48 and kick['joints'] == 31 and kick['targets'] == 0, 'kick counts: %s' % kick)
e = kick['error_mm']['motion']
check(len(e['per_frame']['mean']) == 48 and len(e['per_frame']['max']) == 48, 'kick: per-frame errors')
# the fixture's PINs are the identity and its LBS fitted to a 4-bone skin: the rig is LBS
check(e['mean'] < 0.15 and e['max'] < 10, 'kick: the rig is far from the INS repose: %s' % e)
check('mean_corrected' not in e, 'kick: corrected errors without correctives')
check(kick['error_mm']['unseen']['frames'] == 60, 'kick: no unseen poses')
# CLI.md's keys: rig_error_mm is the file as played (no correctives here) on the motion
check(kick['rig_error_mm'] == {'mean': e['mean'], 'max': e['max']}, 'kick: rig_error_mm %s' % kick.get('rig_error_mm'))
check(all(k in kick for k in ('frames', 'vertices', 'seconds', 'seconds_per_frame', 'bytes')), 'kick: CLI.md keys')
check(walk['targets'] >= 1 and walk['targets'] <= 8, 'walk: targets %d' % walk['targets'])
w = walk['error_mm']['motion']
check(w['mean_corrected'] < w['mean'], 'walk: correctives do not help: %s' % {k: w[k] for k in w if k != 'per_frame'})
check(walk['fit_rms_corrected_mm'] < walk['fit_rms_mm'], 'walk: fit residual not reduced')
check(walk['rig_error_mm']['max'] == w['max_corrected'], 'walk: rig_error_mm is not the corrected file: %s' % walk['rig_error_mm'])
check(rest['rig_error_mm']['mean'] == rest['error_mm']['unseen']['mean'], 'rest: rig_error_mm not on the unseen poses')
check(rest['frames'] == 0 and 'animations' not in gltf('rest.glb'), 'rest: an animation without a motion')

g = gltf('kick.glb')
skin = g['skins'][0]
check(len(skin['joints']) == 31 and g['nodes'][0].get('skin') == 0 and 'mesh' in g['nodes'][0], 'kick: skin')
check(all(k not in g['nodes'][0] for k in ('translation', 'rotation', 'scale', 'matrix')), 'kick: skinned node moved')
check(g['nodes'][1]['name'] == 'Hips', 'kick: joint names: %s' % g['nodes'][1].get('name'))
a = g['animations'][0]
t = g['accessors'][a['samplers'][0]['input']]
check(abs(t['max'][0] - 2.0) < 1e-6 and t['count'] == 49, 'kick: the clip lasts %s s, not 48 / 24' % t['max'])
paths = [c['target']['path'] for c in a['channels']]
check(paths.count('rotation') == 31 and 'translation' in paths and 'weights' not in paths, 'kick: channels %s' % paths)
prim = g['meshes'][0]['primitives'][0]
check('JOINTS_0' in prim['attributes'] and 'WEIGHTS_0' in prim['attributes'] and 'TEXCOORD_0' in prim['attributes'],
      'kick: attributes %s' % prim['attributes'])
check('images' in g, 'kick: no texture')
g = gltf('walk.glb')
prim = g['meshes'][0]['primitives'][0]
names = g['meshes'][0]['extras']['targetNames']
check(len(prim['targets']) == walk['targets'] == len(names), 'walk: targets')
check([c['target']['path'] for c in g['animations'][0]['channels']].count('weights') == 1, 'walk: no weights channel')
check(g['meshes'][0]['extras']['ins_rig']['reference_pose'] == 'rest', 'walk: extras')
PY

# User errors: exit 2, one line, nothing written.
expect_usage() {
  if "$ins" export "$@" > "$tmp/out.txt" 2> "$tmp/err.txt"; then fail "accepted: $*"; else rc=$?; fi
  [ $rc -eq 2 ] || fail "exit $rc, not 2: $*: $(cat "$tmp/err.txt")"
  [ "$(wc -l < "$tmp/err.txt")" -eq 1 ] || fail "not one line: $*: $(cat "$tmp/err.txt")"
}
expect_usage --model "$m" --mesh "$mesh" --format rig-glb --out "$tmp/bad.txt"
expect_usage --mesh "$mesh" --format rig-glb --out "$tmp/bad.glb"
expect_usage --model "$m" --mesh "$mesh" --format rig-glb --draco --out "$tmp/bad.glb"
expect_usage --model "$m" --mesh "$mesh" --format rig-glb --correctives -1 --out "$tmp/bad.glb"
expect_usage --model "$m" --mesh "$mesh" --format rig-glb --corrective-bound 0 --out "$tmp/bad.glb"
expect_usage --model "$m" --mesh "$mesh" --motion walk --format anim-glb --correctives 4 --out "$tmp/bad.glb"
if "$ins" export --model "$m" --mesh "$mesh" --format rig-glb --motion nosuch --out "$tmp/bad.glb" 2> "$tmp/err.txt"; then
  fail "an unknown motion was accepted"
fi
[ ! -e "$tmp/bad.glb" ] && [ ! -e "$tmp/bad.txt" ] || fail "a refused export left a file"

# --viewer plays it (the page and three.js beside the .glb), when three.js is installed.
three=${INS_THREE_DIR:-$(dirname "$0")/../../tools/viewer/node_modules/three}
if [ -d "$three" ]; then
  mkdir -p "$tmp/view"
  INS_THREE_DIR=$three "$ins" export --model "$m" --mesh "$mesh" --format rig-glb --motion walk --frames 30 \
    --out "$tmp/view/walk.glb" --viewer --json > "$tmp/view.json"
  [ -s "$tmp/view/viewer.html" ] && [ -d "$tmp/view/three" ] || fail "--viewer wrote no viewer"
  grep -q '"viewer_bytes": [1-9]' "$tmp/view.json" || fail "--viewer: viewer_bytes 0"
fi

if [ -n "$validator" ] && [ -f "$validator/node_modules/gltf-validator/package.json" ]; then
  node "$validator/validate.js" "$tmp/kick.glb" "$tmp/walk.glb" "$tmp/rest.glb" > "$tmp/validator.txt" 2>&1 ||
    fail "glTF validator: $(cat "$tmp/validator.txt")"
else
  echo "check_rig: skipped: the glTF validator is not installed (scripts/install-deps.sh); every other check passed"
  exit 77
fi
echo "check_rig: ok"
