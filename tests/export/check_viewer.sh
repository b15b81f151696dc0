#!/bin/sh
# ins export --viewer for each glb format: an animated glb, a vertex-animation texture (vat,
# played by the viewer's shader) and a Draco glb sequence. Headless Chromium (driven by
# screenshot.js, which waits for the page's "ready" title) shoots each at two animation
# times (#t=0.1 and #t=0.6): every screenshot must be non-blank and textured (many
# distinct colours on the character), and the two times must differ (the poses differ).
# Each page also gets ready while playing (no #t), without throwing.
# The vat's shader must show what the frames show: at one time its screenshot equals the
# sequence's (up to Draco's quantisation), also for a crowd of 61,152 vertices, whose
# textures wrap into 15 rows of 4096 texels per frame.
# Also: --json's bytes counts the export alone, viewer_bytes the viewer and three.js.
# Skips (exit 77) without chromium, node or three.js.
# Usage: check_viewer.sh INS MAKE_EXPORT_FIXTURE
set -eu
ins=$1
fixture=$2
here=$(cd "$(dirname "$0")" && pwd)
browser=$(command -v chromium || command -v chromium-browser || true)
[ -n "$browser" ] || { echo "check_viewer: skipped: no chromium (scripts/install-deps.sh installs it)"; exit 77; }
command -v node > /dev/null || { echo "check_viewer: skipped: no node (scripts/install-deps.sh installs it)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_viewer: $*"; exit 1; }
"$fixture" "$tmp" 48
mkdir "$tmp/anim"
export_viewer() { # export_viewer OUT ARGS...: ins export with --viewer and --json into OUT.json
  out=$1
  shift
  set +e
  "$ins" export --model "$tmp/model.safetensors" --motion walk --out "$out" --viewer --json "$@" \
    > "$out.json" 2> "$tmp/err"
  rc=$?
  set -e
  if [ $rc -ne 0 ]; then
    grep -q "three.js" "$tmp/err" && { echo "check_viewer: skipped: $(cat "$tmp/err")"; exit 77; }
    fail "export $*: $(cat "$tmp/err")"
  fi
}
json_number() { sed "s/.*\"$2\": \([0-9]*\).*/\1/" "$1"; }
one="--mesh $tmp/canonical.glb --frames 30"
crowd="--mesh $tmp/canonical_crowd.glb --frames 10"
export_viewer "$tmp/anim/walk.glb" $one --format anim-glb
export_viewer "$tmp/vat" $one --format vat
export_viewer "$tmp/seq" $one --format glb-seq --draco
export_viewer "$tmp/crowd-vat" $crowd --format vat
export_viewer "$tmp/crowd-seq" $crowd --format glb-seq
for f in anim/viewer.html anim/three/build/three.module.js anim/three/examples/jsm/loaders/GLTFLoader.js \
         vat/viewer.html vat/three/examples/jsm/loaders/EXRLoader.js \
         seq/viewer.html seq/three/examples/jsm/libs/draco/gltf/draco_decoder.wasm; do
  [ -s "$tmp/$f" ] || fail "$f missing"
done
grep -q "'walk.glb'" "$tmp/anim/viewer.html" || fail "viewer.html does not load walk.glb"
grep -q "'vat.glb'" "$tmp/vat/viewer.html" || fail "the vat viewer does not load vat.glb"
grep -q "'sequence.json'" "$tmp/seq/viewer.html" || fail "the sequence viewer does not load sequence.json"

# bytes: the export alone (the file, or the folder without the viewer); viewer_bytes the rest.
[ "$(json_number "$tmp/anim/walk.glb.json" bytes)" -eq "$(wc -c < "$tmp/anim/walk.glb")" ] ||
  fail "anim-glb: bytes is not the .glb's size: $(cat "$tmp/anim/walk.glb.json")"
viewer=$(cat "$tmp/anim/viewer.html" $(find "$tmp/anim/three" -type f) | wc -c)
[ "$(json_number "$tmp/anim/walk.glb.json" viewer_bytes)" -eq "$viewer" ] ||
  fail "anim-glb: viewer_bytes is not the viewer's size ($viewer): $(cat "$tmp/anim/walk.glb.json")"
for d in vat seq; do
  export_size=$(find "$tmp/$d" -maxdepth 1 -type f ! -name viewer.html -exec cat {} + | wc -c)
  [ "$(json_number "$tmp/$d.json" bytes)" -eq "$export_size" ] ||
    fail "$d: bytes is not the export's size ($export_size): $(cat "$tmp/$d.json")"
done

node "$here/screenshot.js" "$browser" "$tmp" 320x480 \
  "anim/viewer.html#t=0.1" "$tmp/anim-0.1.png" "anim/viewer.html#t=0.6" "$tmp/anim-0.6.png" \
  "vat/viewer.html#t=0.1" "$tmp/vat-0.1.png" "vat/viewer.html#t=0.6" "$tmp/vat-0.6.png" \
  "seq/viewer.html#t=0.1" "$tmp/seq-0.1.png" "seq/viewer.html#t=0.6" "$tmp/seq-0.6.png" \
  anim/viewer.html "$tmp/anim-playing.png" vat/viewer.html "$tmp/vat-playing.png" \
  seq/viewer.html "$tmp/seq-playing.png" \
  "crowd-vat/viewer.html#t=0.15" "$tmp/crowd-vat-0.15.png" "crowd-vat/viewer.html#t=0.65" "$tmp/crowd-vat-0.65.png" \
  "crowd-seq/viewer.html#t=0.65" "$tmp/crowd-seq-0.65.png" ||
  fail "the viewer did not get ready"
/usr/bin/python3 - "$tmp" <<'PY'
import sys
import numpy as np
from PIL import Image
tmp = sys.argv[1]
for kind in ('anim', 'vat', 'seq'):
    a, b = (np.asarray(Image.open(f'{tmp}/{kind}-{t}.png').convert('RGB')).astype(int) for t in ('0.1', '0.6'))
    assert a.shape == b.shape, (kind, a.shape, b.shape)
    for name, im in (('t=0.1', a), ('t=0.6', b)):
        bg = im[im.shape[0] // 2, 2]           # the page's background (left edge, half way down)
        body = np.abs(im - bg).sum(axis=2) > 30
        body[:24, :] = False                   # the caption line at the top
        body[-40:, :] = False                  # the play / time bar at the bottom
        n = int(body.sum())
        px = im[body]
        colours = len({tuple(c) for c in px})
        # Shading alone gives hundreds of greys; the texture gives saturated colours of many hues.
        sat = px.max(axis=1) - px.min(axis=1)
        vivid = px[sat > 40].astype(float)
        r, g, b_ = vivid[:, 0], vivid[:, 1], vivid[:, 2]
        hue = (np.degrees(np.arctan2(np.sqrt(3) * (g - b_), 2 * r - g - b_)) + 360) % 360
        bins = np.bincount((hue // 30).astype(int), minlength=12)
        hues = int((bins > 0.01 * n).sum())
        print(f'{kind} {name}: {n} character pixels, {colours} distinct colours, {len(vivid)} saturated, {hues} of 12 hue bins')
        assert n > 1500, f'{kind} {name}: blank ({n} character pixels)'
        assert colours > 200, f'{kind} {name}: flat ({colours} distinct colours)'
        assert len(vivid) > 0.3 * n and hues >= 4, f'{kind} {name}: not textured ({len(vivid)} saturated pixels, {hues} hues)'
    body = np.ones(a.shape[:2], bool)
    body[:24, :] = False
    body[-40:, :] = False
    diff = int(((np.abs(a - b).sum(axis=2) > 30) & body).sum())
    print(f'{kind}: {diff} pixels differ between the two times')
    assert diff > 200, f'{kind}: the two animation times show the same pose'

def load(name):
    return np.asarray(Image.open(f'{tmp}/{name}.png').convert('RGB')).astype(int)

def differing(a, b):
    d = np.abs(a - b).sum(axis=2) > 30
    d[:24, :] = False
    d[-40:, :] = False
    return int(d.sum())

# The shader's frame is the sequence's frame: the same picture (Draco moves vertices by
# under 0.1 mm), while two times of one export differ by thousands of pixels.
for t in ('0.1', '0.6'):
    same = differing(load(f'vat-{t}'), load(f'seq-{t}'))
    print(f'vat against the Draco sequence at t={t}: {same} pixels differ')
    assert same < 150, f'the vat shader at t={t} does not show the frame the sequence shows'
moved = differing(load('crowd-vat-0.15'), load('crowd-vat-0.65'))
same = differing(load('crowd-vat-0.65'), load('crowd-seq-0.65'))
print(f'crowd (61,152 vertices, rows wrapped): {moved} pixels differ between two times, {same} against the sequence')
assert moved > 200, 'the crowd vat shows the same pose at two times'
assert same < 50, 'the crowd vat (wrapped rows) does not show the frame the sequence shows'
PY
echo "check_viewer: passed"
