#!/bin/sh
# ins export --viewer: headless Chromium loads viewer.html at two animation times (#t=0.1
# and #t=0.6); both screenshots must be non-blank, textured (many distinct colours on the
# character) and differ (the poses differ). Skips (exit 77) without chromium or three.js.
# Usage: check_viewer.sh INS MAKE_EXPORT_FIXTURE
set -eu
ins=$1
fixture=$2
browser=$(command -v chromium || command -v chromium-browser || true)
[ -n "$browser" ] || { echo "check_viewer: skipped: no chromium (scripts/install-deps.sh installs it)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$fixture" "$tmp"
set +e
"$ins" export --model "$tmp/model.safetensors" --mesh "$tmp/canonical.glb" --motion walk --frames 30 \
  --format anim-glb --out "$tmp/walk.glb" --viewer 2> "$tmp/err"
rc=$?
set -e
if [ $rc -ne 0 ]; then
  grep -q "three.js" "$tmp/err" && { echo "check_viewer: skipped: $(cat "$tmp/err")"; exit 77; }
  echo "check_viewer: export failed: $(cat "$tmp/err")"
  exit 1
fi
for f in viewer.html three/build/three.module.js three/examples/jsm/loaders/GLTFLoader.js; do
  [ -s "$tmp/$f" ] || { echo "check_viewer: $f missing"; exit 1; }
done
grep -q "'walk.glb'" "$tmp/viewer.html" || { echo "check_viewer: viewer.html does not load walk.glb"; exit 1; }
for t in 0.1 0.6; do
  # WebGL by SwiftShader (software); file:// modules and the glb need file access.
  timeout 120 "$browser" --headless --no-sandbox --disable-gpu --use-angle=swiftshader \
    --enable-unsafe-swiftshader --allow-file-access-from-files --user-data-dir="$tmp/profile" \
    --window-size=320,480 --virtual-time-budget=5000 --screenshot="$tmp/shot-$t.png" \
    "file://$tmp/viewer.html#t=$t" > "$tmp/chromium.log" 2>&1 || true
  [ -s "$tmp/shot-$t.png" ] || { echo "check_viewer: no screenshot at t=$t"; tail -5 "$tmp/chromium.log"; exit 1; }
done
/usr/bin/python3 - "$tmp/shot-0.1.png" "$tmp/shot-0.6.png" <<'PY'
import sys
import numpy as np
from PIL import Image
a, b = (np.asarray(Image.open(p).convert('RGB')).astype(int) for p in sys.argv[1:3])
assert a.shape == b.shape, (a.shape, b.shape)
for name, im in (('t=0.1', a), ('t=0.6', b)):
    bg = im[-1, -1]                        # the page's background colour (bottom-right corner)
    body = np.abs(im - bg).sum(axis=2) > 30
    body[:24, :] = False                   # the caption line at the top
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
    print(f'{name}: {n} character pixels, {colours} distinct colours, {len(vivid)} saturated, {hues} of 12 hue bins')
    assert n > 1500, f'{name}: blank ({n} character pixels)'
    assert colours > 200, f'{name}: flat ({colours} distinct colours)'
    assert len(vivid) > 0.3 * n and hues >= 4, f'{name}: not textured ({len(vivid)} saturated pixels, {hues} hues)'
diff = int((np.abs(a - b).sum(axis=2) > 30).sum())
print(f'{diff} pixels differ between the two times')
assert diff > 200, 'the two animation times show the same pose'
PY
echo "check_viewer: passed"
