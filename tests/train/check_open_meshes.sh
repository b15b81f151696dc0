#!/bin/sh
# Open meshes from the command line (sample/README.md, "Open meshes").
#   check_open_meshes.sh INS dataset   a toy dataset whose frames each miss a face trains
#       and evaluates, with one warning line each that counts the boundary edges
#   check_open_meshes.sh INS gltf GLB  a glTF character with 6 triangles missing (18
#       boundary edges) synthesises and trains with one warning line each; one missing half
#       its triangles is refused in one line (exit 2), nothing written. Skips (77) without GLB.
set -eu
ins=$1
mode=$2
here=$(dirname "$0")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# one_warning FILE PATTERN: FILE holds exactly one line with "warning:", matching PATTERN
one_warning() {
  [ "$(grep -c 'warning:' "$1")" = 1 ] || { echo "expected one warning line:"; cat "$1"; exit 1; }
  grep 'warning:' "$1" | grep -Eq "$2" || { echo "warning does not match '$2':"; cat "$1"; exit 1; }
  echo "ok: $(grep 'warning:' "$1")"
}

if [ "$mode" = dataset ]; then
  /usr/bin/python3 "$here/make_toy_dataset.py" "$tmp/data" 3
  for f in 0 1 2; do /usr/bin/python3 "$here/open_mesh_inputs.py" ply "$tmp/data/frames/00000$f.ply" 1; done
  "$ins" train --data "$tmp/data" --preset tiny --steps 3 --frame-points 4000 --out "$tmp/m.safetensors" 2> "$tmp/train.err" ||
    { cat "$tmp/train.err"; echo "ins train refused a dataset with one face missing per frame"; exit 1; }
  one_warning "$tmp/train.err" \
    '^ins train: warning: frame [0-2] \(.*frames/00000[0-2]\.ply\) is not watertight \(3 boundary, 0 non-manifold, 0 inconsistently oriented edges; holes about [0-9.e-]+% of the surface\).*later open frames are not reported$'
  "$ins" eval --model "$tmp/m.safetensors" --data "$tmp/data" --points 2000 --json > "$tmp/eval.json" 2> "$tmp/eval.err" ||
    { cat "$tmp/eval.err"; echo "ins eval refused the dataset"; exit 1; }
  one_warning "$tmp/eval.err" '^ins eval: warning: frame 0 .*3 boundary.*; so are 2 other frames$'
  exit 0
fi

glb=${3:-}
if [ -z "$glb" ] || [ ! -r "$glb" ]; then
  echo "SKIP: no glTF character ('$glb'; the shared test data is absent)"
  exit 77
fi
/usr/bin/python3 "$here/open_mesh_inputs.py" glb "$glb" "$tmp/few.glb" few
/usr/bin/python3 "$here/open_mesh_inputs.py" glb "$glb" "$tmp/half.glb" half
"$ins" synth --character "$tmp/few.glb" --motion anim:0 --frames 2 --out "$tmp/few" 2> "$tmp/synth.err" ||
  { cat "$tmp/synth.err"; echo "ins synth refused a character with 18 boundary edges"; exit 1; }
one_warning "$tmp/synth.err" '^ins synth: warning: .*few\.glb: the welded mesh is not watertight \(18 boundary, 0 non-manifold'
"$ins" train --data "$tmp/few" --preset tiny --steps 2 --frame-points 4000 --out "$tmp/few.safetensors" 2> "$tmp/train.err" ||
  { cat "$tmp/train.err"; echo "ins train refused the open character's dataset"; exit 1; }
one_warning "$tmp/train.err" '^ins train: warning: frame [01] .*18 boundary'
set +e
"$ins" synth --character "$tmp/half.glb" --motion anim:0 --frames 2 --out "$tmp/half" 2> "$tmp/half.err"; rc=$?
set -e
[ "$rc" = 2 ] && [ "$(wc -l < "$tmp/half.err")" = 1 ] && grep -q 'holes too large to label' "$tmp/half.err" ||
  { echo "half a character: exit $rc, expected 2 and one line:"; cat "$tmp/half.err"; exit 1; }
[ ! -e "$tmp/half" ] || { echo "a refused synth left its output"; exit 1; }
echo "ok: $(cat "$tmp/half.err")"
