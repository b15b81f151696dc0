#!/bin/sh
# ins export --format rig-glb --viewer: headless Chromium (screenshot.js, which waits for the
# page's "ready" title) shoots the skinned rig at two animation times (#t=0.1, #t=0.6):
# both textured, the two different (three.js skins the mesh and plays the joints), and
# once playing. (Its pictures are not compared with anim-glb's: the viewer frames a
# skinned mesh by other bounds and shades it with skinned normals, a few thousand pixels.)
# Skips (exit 77) without chromium, node or three.js.
# Usage: check_rig_viewer.sh INS MAKE_EXPORT_FIXTURE
set -eu
ins=$1
fixture=$2
here=$(cd "$(dirname "$0")" && pwd)
browser=$(command -v chromium || command -v chromium-browser || true)
[ -n "$browser" ] || { echo "check_rig_viewer: skipped: no chromium (scripts/install-deps.sh installs it)"; exit 77; }
command -v node > /dev/null || { echo "check_rig_viewer: skipped: no node (scripts/install-deps.sh installs it)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_rig_viewer: $*"; exit 1; }
"$fixture" "$tmp"
mkdir "$tmp/rig"
if ! "$ins" export --model "$tmp/model.safetensors" --mesh "$tmp/canonical.glb" --motion walk --frames 30 \
     --format rig-glb --out "$tmp/rig/walk.glb" --viewer > /dev/null 2> "$tmp/err"; then
  grep -q "three.js" "$tmp/err" && { echo "check_rig_viewer: skipped: $(cat "$tmp/err")"; exit 77; }
  fail "export rig-glb: $(cat "$tmp/err")"
fi
node "$here/screenshot.js" "$browser" "$tmp" 320x480 \
  "rig/viewer.html#t=0.1" "$tmp/rig-0.1.png" "rig/viewer.html#t=0.6" "$tmp/rig-0.6.png" \
  rig/viewer.html "$tmp/rig-playing.png" || fail "the viewer did not get ready"
/usr/bin/python3 - "$tmp" <<'PY'
import sys
import numpy as np
from PIL import Image
tmp = sys.argv[1]
def load(name):
    return np.asarray(Image.open(f'{tmp}/{name}.png').convert('RGB')).astype(int)
def body_of(im):
    bg = im[im.shape[0] // 2, 2]
    body = np.abs(im - bg).sum(axis=2) > 30
    body[:24, :] = False   # the caption line
    body[-40:, :] = False  # the play / time bar
    return body
def differing(a, b):
    d = np.abs(a - b).sum(axis=2) > 30
    d[:24, :] = False
    d[-40:, :] = False
    return int(d.sum())
for t in ('0.1', '0.6'):
    im = load(f'rig-{t}')
    body = body_of(im)
    n = int(body.sum())
    px = im[body]
    sat = px.max(axis=1) - px.min(axis=1)
    vivid = int((sat > 40).sum())
    print(f'rig t={t}: {n} character pixels, {vivid} saturated')
    assert n > 1500, f'rig t={t}: blank ({n} character pixels)'
    assert vivid > 0.3 * n, f'rig t={t}: not textured ({vivid} saturated of {n})'
moved = differing(load('rig-0.1'), load('rig-0.6'))
print(f'rig: {moved} pixels differ between the two times')
assert moved > 200, 'the rig shows the same pose at two times'
PY
echo "check_rig_viewer: passed"
