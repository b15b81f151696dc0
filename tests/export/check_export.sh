#!/bin/sh
# ins export from the command line: every format, the JSON, user errors (exit 2, one line),
# NaN poses, and SIGKILL mid-export leaving no half folder.
# Usage: check_export.sh INS MAKE_EXPORT_FIXTURE [VALIDATOR_DIR]
# With VALIDATOR_DIR (tools/validator, installed), every kind of .glb written must pass the
# Khronos glTF validator with 0 errors.
set -eu
ins=$1
fixture=$2
validator=${3:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$fixture" "$tmp"
m="$tmp/model.safetensors"
fail() { echo "check_export: $*"; exit 1; }

# Every format; the JSON has the contract's keys, and the counts are right.
for f in anim-glb glb-seq vat ply; do
  out="$tmp/out-$f"
  [ $f = anim-glb ] && out="$tmp/walk.glb"
  "$ins" export --model "$m" --mesh "$tmp/canonical.glb" --motion walk --frames 4 --format $f --out "$out" --json > "$tmp/$f.json"
  for k in frames vertices seconds seconds_per_frame bytes; do
    grep -q "\"$k\": " "$tmp/$f.json" || fail "$f: JSON lacks $k: $(cat "$tmp/$f.json")"
  done
  grep -q '"frames": 4,' "$tmp/$f.json" || fail "$f: not 4 frames: $(cat "$tmp/$f.json")"
  grep -q '"failed_vertices": 0' "$tmp/$f.json" || fail "$f: failed vertices: $(cat "$tmp/$f.json")"
done
[ "$(ls "$tmp/out-ply" | wc -l)" -eq 4 ] || fail "ply: not 4 files"
[ -s "$tmp/out-ply/frame_000003.ply" ] || fail "ply: frame 3 missing"
[ -s "$tmp/out-glb-seq/frame_000003.glb" ] || fail "glb-seq: frame 3 missing"
for x in positions.exr normals.exr vat.glb; do [ -s "$tmp/out-vat/$x" ] || fail "vat: $x missing"; done
# anim-glb as a player reads it: the clip lasts frames / fps (4 frames at --fps 8: 0.5 s),
# the default weights are frame 0's, the targets are named.
"$ins" export --model "$m" --mesh "$tmp/canonical.glb" --motion walk --frames 4 --fps 8 --format anim-glb --out "$tmp/loop.glb"
/usr/bin/python3 - "$tmp/loop.glb" <<'PY' || fail "anim-glb: loop length, default pose or target names wrong"
import json, struct, sys
data = open(sys.argv[1], 'rb').read()
n = struct.unpack_from('<I', data, 12)[0]
g = json.loads(data[20:20 + n])
times = g['accessors'][g['animations'][0]['samplers'][0]['input']]
assert abs(times['max'][0] - 4 / 8) < 1e-6, times
mesh = g['meshes'][0]
assert mesh['weights'] == [1, 0, 0, 0], mesh['weights']
assert mesh['extras']['targetNames'] == ['frame_%06d' % k for k in range(4)], mesh['extras']
PY
# glb-seq: one texture beside the frames, an index with the frame rate; --embed-texture
# puts it in every frame instead.
for x in texture.png sequence.json; do [ -s "$tmp/out-glb-seq/$x" ] || fail "glb-seq: $x missing"; done
grep -q '"fps": [1-9]' "$tmp/out-glb-seq/sequence.json" || fail "glb-seq: no frame rate: $(cat "$tmp/out-glb-seq/sequence.json")"
"$ins" export --model "$m" --mesh "$tmp/canonical.glb" --motion walk --frames 2 --format glb-seq --embed-texture --out "$tmp/embedded"
[ ! -e "$tmp/embedded/texture.png" ] || fail "--embed-texture: texture.png written"
[ "$(wc -c < "$tmp/embedded/frame_000001.glb")" -gt "$(($(wc -c < "$tmp/out-glb-seq/frame_000001.glb") + $(wc -c < "$tmp/out-glb-seq/texture.png")))" ] ||
  fail "--embed-texture: the frame does not hold the texture"
bytes=$(sed 's/.*"bytes": \([0-9]*\).*/\1/' "$tmp/glb-seq.json")
[ "$bytes" -eq "$(cat "$tmp"/out-glb-seq/* | wc -c)" ] || fail "glb-seq: bytes $bytes is not the folder's size"
# bytes = what is on disk
bytes=$(sed 's/.*"bytes": \([0-9]*\).*/\1/' "$tmp/ply.json")
[ "$bytes" -eq "$(cat "$tmp"/out-ply/* | wc -c)" ] || fail "ply: bytes $bytes is not the folder's size"
# Draco frames are smaller than plain ones; the untextured .ply mesh works too.
"$ins" export --model "$m" --mesh "$tmp/canonical.glb" --motion walk --frames 4 --format glb-seq --draco --out "$tmp/draco" --json > "$tmp/draco.json"
plain=$(sed 's/.*"bytes": \([0-9]*\).*/\1/' "$tmp/glb-seq.json")
small=$(sed 's/.*"bytes": \([0-9]*\).*/\1/' "$tmp/draco.json")
[ "$small" -lt "$plain" ] || fail "Draco ($small bytes) is not smaller than plain glb ($plain)"
"$ins" export --model "$m" --mesh "$tmp/canonical.ply" --motion arms --frames 2 --format anim-glb --out "$tmp/arms.glb"
[ -s "$tmp/arms.glb" ] || fail "anim-glb from a .ply mesh missing"
if [ -n "$validator" ] && [ -f "$validator/node_modules/gltf-validator/package.json" ]; then
  node "$validator/validate.js" "$tmp/walk.glb" "$tmp/out-glb-seq/frame_000003.glb" "$tmp/draco/frame_000003.glb" \
    "$tmp/out-vat/vat.glb" "$tmp/embedded/frame_000001.glb" > "$tmp/validator.txt" 2>&1 ||
    fail "glTF validator: $(cat "$tmp/validator.txt")"
else
  not_validated=1 # every other check still runs; the test then reports a skip, not a pass
fi
[ -z "$(find "$tmp" -name '*.tmp*')" ] || fail "temporary files left: $(find "$tmp" -name '*.tmp*')"

# --motion data: a dataset on the same (built-in) skeleton.
"$ins" synth --motion squat --frames 3 --cells 32 --out "$tmp/ds"
"$ins" export --model "$m" --mesh "$tmp/canonical.glb" --motion data --data "$tmp/ds" --format ply --out "$tmp/data" --json > "$tmp/data.json"
grep -q '"frames": 3,' "$tmp/data.json" || fail "--motion data: not the dataset's 3 frames"

expect2() { # expect2 NAME ARGS...: exit status 2 and one line on stderr
  name=$1
  shift
  set +e
  "$ins" export "$@" > /dev/null 2> "$tmp/err"
  rc=$?
  set -e
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2 ($(cat "$tmp/err"))"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "$name: not one line: $(cat "$tmp/err")"
}
base="--model $m --mesh $tmp/canonical.glb --motion walk --frames 2"
expect2 "no --out" --model "$m" --mesh "$tmp/canonical.glb" --motion walk --format ply
expect2 "bad format" $base --format fbx --out "$tmp/x"
expect2 "draco for ply" $base --format ply --draco --out "$tmp/x"
expect2 "embed-texture for vat" $base --format vat --embed-texture --out "$tmp/x"
expect2 "viewer for ply" $base --format ply --viewer --out "$tmp/x"
expect2 "anim-glb not .glb" $base --format anim-glb --out "$tmp/x.gltf"
expect2 "bad frames" $base --format ply --frames 0 --out "$tmp/x"
expect2 "bad fps" $base --format ply --fps -3 --out "$tmp/x"
expect2 "unknown motion" --model "$m" --mesh "$tmp/canonical.glb" --motion moonwalk --format ply --out "$tmp/x"
expect2 "data without --data" --model "$m" --mesh "$tmp/canonical.glb" --motion data --format ply --out "$tmp/x"
expect2 "missing mesh" --model "$m" --mesh "$tmp/none.glb" --motion walk --format ply --out "$tmp/x"
expect2 "missing model" --model "$tmp/none.safetensors" --mesh "$tmp/canonical.glb" --motion walk --format ply --out "$tmp/x"
expect2 "too many frames" --model "$m" --mesh "$tmp/canonical.glb" --motion data --data "$tmp/ds" --frames 9 --format ply --out "$tmp/x"
mkdir "$tmp/foreign" && touch "$tmp/foreign/keep.txt"
expect2 "foreign folder" $base --format ply --out "$tmp/foreign"
[ -e "$tmp/foreign/keep.txt" ] || fail "a foreign folder was touched"
[ ! -e "$tmp/x" ] || fail "a failed export left $tmp/x"
# NaN in a pose: the dataset's bones with one value made NaN.
cp -r "$tmp/ds" "$tmp/nan"
/usr/bin/python3 - "$tmp/nan/poses.safetensors" <<'PY'
import json, struct, sys
p = sys.argv[1]
b = bytearray(open(p, 'rb').read())
n = struct.unpack('<Q', b[:8])[0]
h = json.loads(b[8:8 + n])
start = 8 + n + h['bones']['data_offsets'][0]
b[start + 4 * 15:start + 4 * 16] = struct.pack('<f', float('nan'))  # frame 0, bone 1, t_x
open(p, 'wb').write(bytes(b))
PY
expect2 "NaN pose" --model "$m" --mesh "$tmp/canonical.glb" --motion data --data "$tmp/nan" --format ply --out "$tmp/x"
grep -qi "finite\|nan" "$tmp/err" || fail "NaN pose: the message does not say so: $(cat "$tmp/err")"

# SIGKILL mid-export (once frames are being written): PATH must not exist (first), or be
# the old export (second).
long="--model $m --mesh $tmp/canonical.glb --motion random --frames 5000 --format ply"
kill_mid_export() { # kill_mid_export PATH: start a long export, SIGKILL it after its 3rd frame
  "$ins" export $long --out "$1" 2> /dev/null &
  pid=$!
  i=0
  until [ -n "$(ls "$1".tmp-*/frame_000002.ply 2> /dev/null)" ]; do
    i=$((i + 1))
    [ $i -lt 600 ] || { kill -9 $pid; fail "the export wrote no frames in 60 s"; }
    kill -0 $pid 2> /dev/null || fail "the long export ended before it was killed"
    sleep 0.1
  done
  kill -9 $pid
  wait $pid 2> /dev/null || true
}
kill_mid_export "$tmp/killed"
[ ! -e "$tmp/killed" ] || fail "a killed export left $tmp/killed"
"$ins" export $base --format ply --out "$tmp/killed"
kill_mid_export "$tmp/killed"
[ "$(ls "$tmp/killed" | wc -l)" -eq 2 ] || fail "a killed export changed the old export in $tmp/killed"
if [ -n "${not_validated:-}" ]; then
  echo "check_export: skipped: the glTF validator is not installed (scripts/install-deps.sh); every other check passed"
  exit 77
fi
echo "check_export: all passed"
