#!/bin/sh
# ins compare's report.html on a toy dataset with tiny models (INS, a SNARF-style per-frame
# model, LBS): the page has report.md's tables and the charts; its player (one viewport per
# column: ground truth, then each method) gets ready in headless Chromium (screenshot.js of
# tests/export/, which waits for the "ready" title) and is shot at two frames: every
# column shows a body, and the two frames differ. player/ holds a glb per column and frame,
# report.json's player_bytes is what player/ and three/ take; --no-player writes the
# report alone over the earlier output (folders and all), with player_bytes 0.
# Skips (exit 77) without chromium, node or three.js (compare then warns and leaves the
# player out).
# Usage: check_compare_report.sh INS
set -eu
ins=$1
here=$(cd "$(dirname "$0")" && pwd)
browser=$(command -v chromium || command -v chromium-browser || true)
[ -n "$browser" ] || { echo "check_compare_report: skipped: no chromium (scripts/install-deps.sh installs it)"; exit 77; }
command -v node > /dev/null || { echo "check_compare_report: skipped: no node (scripts/install-deps.sh installs it)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_compare_report: $*"; exit 1; }
/usr/bin/python3 "$here/../train/make_toy_dataset.py" "$tmp/data" 4
"$ins" train --data "$tmp/data" --preset tiny --variant snarf --steps 150 --out "$tmp/snarf.safetensors" > /dev/null
"$ins" train --data "$tmp/data" --preset tiny --steps 60 --out "$tmp/ins.safetensors" > /dev/null
models="ins=$tmp/ins.safetensors,snarf=$tmp/snarf.safetensors,lbs=lbs"

"$ins" compare --data "$tmp/data" --models "$models" --res 24 --points 5000 --out "$tmp/cmp" --json \
  > "$tmp/c.json" 2> "$tmp/err" || fail "compare: $(cat "$tmp/err")"
if grep -q "no three.js" "$tmp/err"; then
  [ ! -e "$tmp/cmp/player" ] || fail "a player without three.js"
  echo "check_compare_report: skipped: $(cat "$tmp/err")"
  exit 77
fi
html=$tmp/cmp/report.html
[ -s "$html" ] || fail "no report.html"
# report.md's tables as HTML tables, its method list, the charts by relative path
for s in '<table>' '<th>iou_surface</th>' '<td>lbs</td>' '<td>snarf</td>' '<td>per-frame</td>' \
         '<strong>ins</strong>' '<img src="iou_bbox.png"' '<img src="contact_sheet.png"' \
         '<img src="vertices_per_frame.png"' "'ins viewer: ready'"; do
  grep -qF "$s" "$html" || fail "report.html lacks $s"
done
for c in 0-ground-truth 1-ins 2-snarf 3-lbs; do
  for f in 000000 000001 000002 000003; do
    [ -s "$tmp/cmp/player/$c/$f.glb" ] || fail "no player/$c/$f.glb"
  done
done
[ -s "$tmp/cmp/three/build/three.module.js" ] || fail "no three/ beside report.html"
on_disk=$(find "$tmp/cmp/player" "$tmp/cmp/three" -type f -exec cat {} + | wc -c)
grep -q "\"player_bytes\": $on_disk[,}]" "$tmp/c.json" ||
  fail "player_bytes is not what player/ and three/ take ($on_disk): $(cat "$tmp/c.json")"
echo "player: $on_disk bytes, of which meshes $(find "$tmp/cmp/player" -type f -exec cat {} + | wc -c)"

node "$here/../export/screenshot.js" "$browser" "$tmp/cmp" 960x600 \
  "report.html#f=0" "$tmp/f0.png" "report.html#f=3" "$tmp/f3.png" report.html "$tmp/playing.png" ||
  fail "the player did not get ready"
/usr/bin/python3 - "$tmp" 4 <<'PY'
import sys
import numpy as np
from PIL import Image
tmp, columns = sys.argv[1], int(sys.argv[2])
bg = np.array([0x3a, 0x40, 0x48])
def load(name):
    return np.asarray(Image.open(f'{tmp}/{name}.png').convert('RGB')).astype(int)
bar = np.array([0x2a, 0x2f, 0x36])
def view(im):
    # the player: the rows whose left edge is its background, less the labels; as wide as
    # its play bar below (the page's scroll bar is beside it)
    rows = np.nonzero(np.abs(im[:, 2] - bg).sum(axis=1) < 12)[0]
    assert len(rows) > 200, f'no player at the top of the page ({len(rows)} rows)'
    cols = np.nonzero(np.abs(im[rows[-1] + 4] - bar).sum(axis=1) < 12)[0]
    assert len(cols) > 600, f'no play bar under the player ({len(cols)} pixels)'
    return im[rows[0] + 24:rows[-1] + 1, :cols[-1] + 1]
a, b = view(load('f0')), view(load('f3'))
assert a.shape == b.shape, (a.shape, b.shape)
for name, im in (('frame 0', a), ('frame 3', b)):
    body = np.abs(im - bg).sum(axis=2) > 30
    w = im.shape[1]
    for c in range(columns):
        n = int(body[:, c * w // columns + 2:(c + 1) * w // columns - 2].sum())
        print(f'{name}, column {c}: {n} body pixels')
        assert n > 2000, f'{name}: column {c} is empty ({n} body pixels)'
moved = np.abs(a - b).sum(axis=2) > 30
w = a.shape[1]
for c in range(columns):
    diff = int(moved[:, c * w // columns:(c + 1) * w // columns].sum())
    print(f'column {c}: {diff} pixels differ between frames 0 and 3')
    assert diff > 300, f'column {c} looks the same at both frames'
PY

# --no-player: the report alone, replacing the output above with its folders
"$ins" compare --data "$tmp/data" --models "$models" --res 24 --points 5000 --frames 0,1 --no-player \
  --out "$tmp/cmp" --json > "$tmp/n.json"
[ ! -e "$tmp/cmp/player" ] && [ ! -e "$tmp/cmp/three" ] || fail "--no-player left player/ or three/"
grep -q '"player_bytes": 0[,}]' "$tmp/n.json" || fail "--no-player: player_bytes is not 0: $(cat "$tmp/n.json")"
grep -qF '<td>lbs</td>' "$tmp/cmp/report.html" || fail "--no-player: report.html lacks the table"
! grep -q 'three/build\|INS_PLAYER' "$tmp/cmp/report.html" || fail "--no-player: report.html has the player"
if ls "$tmp" | grep -q 'tmp-\|old-'; then fail "temporary folders left behind: $(ls "$tmp")"; fi
echo "check_compare_report: passed"
