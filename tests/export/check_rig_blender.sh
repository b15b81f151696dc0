#!/bin/sh
# Blender (Debian's 3.4) imports rig-glb headless: an armature with the skeleton's bones,
# the skinned mesh, a shape key per corrective and an action over the motion's frames
# (blender_import_rig.py), and the mesh Blender deforms at three frames is the INS repose
# (the same walk exported as ply) within 10 mm. Skips (exit 77) when blender is not installed.
# Usage: check_rig_blender.sh INS MAKE_EXPORT_FIXTURE
set -eu
ins=$1
fixture=$2
here=$(cd "$(dirname "$0")" && pwd)
command -v blender > /dev/null || { echo "check_rig_blender: skipped: no blender (apt-get install blender)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_rig_blender: $*"; exit 1; }
"$fixture" "$tmp"
"$ins" export --model "$tmp/model.safetensors" --mesh "$tmp/canonical.glb" --format rig-glb --motion walk \
  --frames 30 --fps 30 --correctives 8 --corrective-bound 0.05 --out "$tmp/walk.glb" --json > "$tmp/walk.json"
targets=$(sed 's/.*"targets": \([0-9]*\).*/\1/' "$tmp/walk.json")
[ "$targets" -ge 1 ] || fail "no correctives to import: $(cat "$tmp/walk.json")"
"$ins" export --model "$tmp/model.safetensors" --mesh "$tmp/canonical.ply" --format ply --motion walk \
  --frames 30 --fps 30 --out "$tmp/walk-ply"
run() { # run FILE FRAMES TARGETS [PLY_DIR]
  HOME=$tmp blender -b --factory-startup --python-exit-code 1 -P "$here/blender_import_rig.py" -- \
    "$1" 31 "$2" 30 "$3" ${4:-} > "$tmp/blender.txt" 2>&1 || fail "$1: $(grep -E 'blender_import_rig|Error|error' "$tmp/blender.txt" | head -20)"
  grep 'blender_import_rig' "$tmp/blender.txt"
}
run "$tmp/walk.glb" 30 "$targets" "$tmp/walk-ply"
"$ins" export --model "$tmp/model.safetensors" --mesh "$tmp/canonical.glb" --format rig-glb --out "$tmp/rest.glb"
run "$tmp/rest.glb" 0 0
echo "check_rig_blender: passed"
