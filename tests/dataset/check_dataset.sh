#!/bin/sh
# ins dataset from the command line (docs/DATASET.md, "Building a dataset from your meshes").
# usage: check_dataset.sh INS DATASET_MD [gltf CHARACTER.glb | nodes]
# Round trips: an `ins synth` dataset exported as per-frame meshes plus its motion
# (POSES.json, BVH; metres and centimetres, +Y and +Z up, matched by index and by name)
# is rebuilt by `ins dataset` and must equal the original within 1e-5 and train; bad inputs
# give exit 2, one line that names the frame, and no output. With "gltf", the motion comes
# from a glTF character's animation instead (skips, exit 77, when the file is absent). With
# "nodes", only glTF frames whose nodes scale and turn them, against the same PLY frames.
set -eu
ins=$1
doc=$2
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export_dataset() { python3 "$here/export_dataset.py" "$@"; }
compare() { python3 "$here/compare_datasets.py" "$@"; }
fail() { echo "dataset: $*"; exit 1; }

if [ "${3:-}" = gltf ]; then
  glb=$4
  [ -r "$glb" ] || { echo "skipped: $glb is absent"; exit 77; }
  # synth samples 3 of the animation's 61 frames (at 30 fps): 0, 30 and 60.
  "$ins" synth --character "$glb" --motion anim:0 --frames 3 --out "$tmp/synth" 2>/dev/null
  "$ins" dataset --meshes "$tmp/synth/frames" --motion "$glb" --frames 0,30,60 \
    --rest "$tmp/synth/rest/mesh.ply" --out "$tmp/rebuilt" --json > "$tmp/out.json"
  grep -q '"correspondence": true' "$tmp/out.json" || fail "glTF: no correspondence: $(cat "$tmp/out.json")"
  compare "$tmp/synth" "$tmp/rebuilt" 1e-5
  # Every other frame of the animation (31 of its 61) is the animation sampled at 15 fps.
  "$ins" synth --character "$glb" --motion anim:0 --frames 31 --out "$tmp/synth31" 2>/dev/null
  "$ins" dataset --meshes "$tmp/synth31/frames" --motion "$glb" --fps 15 --out "$tmp/rebuilt31"
  compare "$tmp/synth31" "$tmp/rebuilt31" 1e-5
  # glTF is in metres whatever --units says for the meshes: read as centimetres they no
  # longer fit the skeleton.
  set +e
  msg=$("$ins" dataset --meshes "$tmp/synth/frames" --motion "$glb" --frames 0,30,60 --units cm --out "$tmp/bad" 2>&1)
  rc=$?
  set -e
  [ "$rc" = 2 ] && [ ! -e "$tmp/bad" ] || fail "glTF: meshes in cm: exit $rc ($msg)"
  case "$msg" in *"frame 0 ($tmp/synth/frames/000000.ply) does not match its posed skeleton"*) ;;
    *) fail "glTF: meshes in cm: $msg" ;; esac
  echo "ok: $msg"
  echo "dataset cli (glTF motion): ok"
  exit 0
fi

"$ins" synth --character limb --motion bend:0:60 --frames 4 --seed 1 --out "$tmp/limb" 2>/dev/null

if [ "${3:-}" = nodes ]; then
  # glTF frames are read in scene space: stored in centimetres and +Z up, on a node turned
  # back to +Y up under a root scaled by 0.01 (as Blender writes them), they are in metres
  # and +Y up, and give the same dataset as PLY frames in centimetres and +Z up read with
  # --units cm --up z (the motion, POSES.json, in centimetres and +Z up for both).
  export_dataset "$tmp/limb" "$tmp/cm" --scale 100 --z-up --ply --names
  export_dataset "$tmp/limb" "$tmp/nodes" --scale 100 --z-up --glb --glb-nodes --names
  "$ins" dataset --meshes "$tmp/cm/meshes" --motion "$tmp/cm/poses.json" --units cm --up z --out "$tmp/ply"
  "$ins" dataset --meshes "$tmp/nodes/meshes" --motion "$tmp/nodes/poses.json" --motion-units cm \
    --motion-up z --out "$tmp/glb"
  compare "$tmp/ply" "$tmp/glb" 1e-5
  compare "$tmp/limb" "$tmp/glb" 1e-5
  echo "dataset cli (glTF frames in scene space): ok"
  exit 0
fi

# OBJ meshes and POSES.json in metres, matched by index, no rest mesh.
export_dataset "$tmp/limb" "$tmp/m"
"$ins" dataset --meshes "$tmp/m/meshes" --motion "$tmp/m/poses.json" --out "$tmp/r1" --json > "$tmp/r1.json"
grep -q '"frames": 4, "joints": 3, "vertices_per_frame": 1976, "open_frames": 0, "correspondence": false' "$tmp/r1.json" ||
  fail "unexpected JSON: $(cat "$tmp/r1.json")"
compare "$tmp/limb" "$tmp/r1" 1e-5
[ ! -e "$tmp/r1/rest" ] || fail "a rest/ directory without --rest"

# Binary glTF meshes, matched by the frame names in POSES.json.
export_dataset "$tmp/limb" "$tmp/glb" --glb --names
"$ins" dataset --meshes "$tmp/glb/meshes/*.glb" --motion "$tmp/glb/poses.json" --match name --out "$tmp/r0"
compare "$tmp/limb" "$tmp/r0" 1e-5

# ASCII PLY meshes in centimetres, +Z up, named scan_NNN, with a BVH too; matched by name.
export_dataset "$tmp/limb" "$tmp/cm" --scale 100 --z-up --ply --names --bvh
"$ins" dataset --meshes "$tmp/cm/meshes/scan_*.ply" --motion "$tmp/cm/poses.json" --units cm --up z \
  --match name --rest "$tmp/limb/rest/mesh.ply" --out "$tmp/r2/" --json > "$tmp/r2.json"
grep -q '"correspondence": true' "$tmp/r2.json" || fail "no correspondence with --rest: $(cat "$tmp/r2.json")"
compare "$tmp/limb" "$tmp/r2" 1e-5
cmp "$tmp/limb/rest/mesh.ply" "$tmp/r2/rest/mesh.ply" >/dev/null || compare "$tmp/limb" "$tmp/r2" 1e-5
"$ins" dataset --meshes "$tmp/cm/meshes" --motion "$tmp/cm/motion.bvh" --units cm --up z --out "$tmp/r3"
compare "$tmp/limb" "$tmp/r3" 1e-5
# The BVH's frame numbers in the names: scan_001..scan_003 are motion frames 1-3.
rm "$tmp/cm/meshes/scan_000.ply"
"$ins" dataset --meshes "$tmp/cm/meshes" --motion "$tmp/cm/motion.bvh" --units cm --up z --match name \
  --out "$tmp/r4" --json | grep -q '"frames": 3' || fail "name matching with a BVH"
# Index matching with --frames: the same three meshes are motion frames 1-3.
"$ins" dataset --meshes "$tmp/cm/meshes" --motion "$tmp/cm/motion.bvh" --units cm --up z --frames 1-3 \
  --out "$tmp/r5"
cmp "$tmp/r4/poses.safetensors" "$tmp/r5/poses.safetensors" || fail "--frames 1-3 and --match name differ"
# The same meshes (+Z up, cm) with the +Y up motion in metres.
"$ins" dataset --meshes "$tmp/cm/meshes" --motion "$tmp/m/poses.json" --units cm --up z --motion-units m \
  --motion-up y --frames 1-3 --out "$tmp/r7"
compare "$tmp/r5" "$tmp/r7" 1e-5

# A branching skeleton: the built-in character's 31 CMU joints, through a millimetre, +Z up BVH.
"$ins" synth --motion walk --frames 2 --out "$tmp/walk" 2>/dev/null
export_dataset "$tmp/walk" "$tmp/mm" --scale 1000 --z-up --bvh
"$ins" dataset --meshes "$tmp/mm/meshes" --motion "$tmp/mm/motion.bvh" --units mm --up z --out "$tmp/r8" --json |
  grep -q '"frames": 2, "joints": 31' || fail "the walk from a BVH in mm"
compare "$tmp/walk" "$tmp/r8" 1e-5

# A rebuilt dataset trains.
"$ins" train --data "$tmp/r1" --preset tiny --steps 2 --out "$tmp/r1.safetensors" > "$tmp/train.log" 2>&1 ||
  { cat "$tmp/train.log"; fail "ins train failed on the rebuilt dataset"; }
[ -s "$tmp/r1.safetensors" ]

# An open mesh (one face removed) is accepted with one warning; a mesh with a large hole
# (a window cut into the side of the middle segment) is refused, naming its frame.
cp -r "$tmp/m" "$tmp/open"
awk '/^f / && !done { done = 1; next } { print }' "$tmp/m/meshes/000001.obj" > "$tmp/open/meshes/000001.obj"
"$ins" dataset --meshes "$tmp/open/meshes" --motion "$tmp/m/poses.json" --out "$tmp/r6" --json \
  > "$tmp/r6.json" 2> "$tmp/r6.err"
grep -q '"open_frames": 1' "$tmp/r6.json" || fail "open frame not counted: $(cat "$tmp/r6.json")"
[ "$(wc -l < "$tmp/r6.err")" = 1 ] && grep -q 'warning: frame 1 .*not watertight' "$tmp/r6.err" ||
  fail "open-mesh warning: $(cat "$tmp/r6.err")"
cp -r "$tmp/m" "$tmp/holes"
awk '/^v / { n++; x[n] = $2; y[n] = $3 }
     /^f / { cut = 1; for (i = 2; i <= 4; i++) if (x[$i] < 0.02 || y[$i] < 0.2 || y[$i] > 0.5) cut = 0; if (cut) next }
     { print }' "$tmp/m/meshes/000002.obj" > "$tmp/holes/meshes/000002.obj"

# Bad inputs: exit 2, one line on stderr that contains what is expected, no output.
mkdir "$tmp/full" && touch "$tmp/full/x"
cp -r "$tmp/m" "$tmp/garbage" && echo garbage > "$tmp/garbage/meshes/000002.obj"
cp -r "$tmp/m" "$tmp/shifted"
awk '/^v / { $2 += 0.6 } { print }' "$tmp/m/meshes/000002.obj" > "$tmp/shifted/meshes/000002.obj"
mkdir "$tmp/three" && cp "$tmp"/m/meshes/00000[0-2].obj "$tmp/three/"
mkdir "$tmp/nonum" && cp "$tmp/m/meshes/000000.obj" "$tmp/nonum/first.obj"
expect2() {
  want=$1
  shift
  set +e
  msg=$("$ins" dataset "$@" --out "$tmp/bad" 2>&1 >/dev/null)
  rc=$?
  set -e
  [ "$rc" = 2 ] || fail "dataset $*: exit $rc, expected 2 ($msg)"
  [ "$(printf '%s\n' "$msg" | wc -l)" = 1 ] || fail "dataset $*: not one line: $msg"
  case "$msg" in *"$want"*) ;; *) fail "dataset $*: '$msg' does not say '$want'" ;; esac
  [ ! -e "$tmp/bad" ] || fail "dataset $*: a refused run left its output"
  echo "ok: $msg"
}
J=$tmp/m/poses.json
expect2 "motion frame 3 has no mesh: 3 meshes, but the motion has 4 frames" --meshes "$tmp/three" --motion "$J"
expect2 "frame 3 ($tmp/m/meshes/000003.obj) has no motion frame" --meshes "$tmp/m/meshes" --motion "$J" --frames 0-2
expect2 "frame 0 ($tmp/cm/meshes/scan_001.ply) does not match its posed skeleton: the joints span" \
  --meshes "$tmp/cm/meshes" --motion "$tmp/cm/motion.bvh" --up z --frames 1-3 --motion-units cm  # meshes in cm, read as m
expect2 "frame 0 ($tmp/cm/meshes/scan_001.ply) does not match" --meshes "$tmp/cm/meshes" --motion "$J" \
  --units cm --motion-units m --frames 1-3                        # +Z up meshes, a +Y up motion
expect2 "frame 2 ($tmp/shifted/meshes/000002.obj) does not match its posed skeleton" --meshes "$tmp/shifted/meshes" --motion "$J"
expect2 "frame 2: $tmp/garbage/meshes/000002.obj" --meshes "$tmp/garbage/meshes" --motion "$J"
expect2 "frame 2 ($tmp/holes/meshes/000002.obj)" --meshes "$tmp/holes/meshes" --motion "$J"
expect2 "no .ply, .obj, .glb or .gltf files" --meshes "$tmp/nothing/*.obj" --motion "$J"
expect2 "the rest mesh: $tmp/missing.ply: No such file" --meshes "$tmp/m/meshes" --motion "$J" --rest "$tmp/missing.ply"
expect2 "cannot open $tmp/missing.json" --meshes "$tmp/m/meshes" --motion "$tmp/missing.json"
expect2 "first.obj: its name has no frame number" --meshes "$tmp/nonum" --motion "$J" --match name
expect2 "is no frame's \"name\"" --meshes "$tmp/m/meshes" --motion "$tmp/cm/poses.json" --match name
# Malformed POSES.json files, each made from the good one.
bad_poses() {
  python3 - "$J" "$tmp/bad.json" "$1" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
exec(sys.argv[3])
json.dump(p, open(sys.argv[2], 'w'))
PY
}
bad_poses "p['frames'][1]['rotations'][2] = [0, 0, 0, 0]"
expect2 "frame 1, joint 2 ('Tip'): not a quaternion" --meshes "$tmp/m/meshes" --motion "$tmp/bad.json"
bad_poses "p['frames'][3]['rotations'].pop()"
expect2 "frame 3 needs 'rotations' for each of the 3 joints" --meshes "$tmp/m/meshes" --motion "$tmp/bad.json"
bad_poses "p['skeleton']['parents'][1] = 2"
expect2 "joint 1 ('Middle') has a bad parent" --meshes "$tmp/m/meshes" --motion "$tmp/bad.json"
bad_poses "p['skeleton']['rest'][2] = [0, 'x', 0]"
expect2 "the rest position of joint 2 ('Tip') is not 3 finite numbers" --meshes "$tmp/m/meshes" --motion "$tmp/bad.json"
bad_poses "p['rotation'] = 'euler'"
expect2 "'rotation' must be" --meshes "$tmp/m/meshes" --motion "$tmp/bad.json"
bad_poses "p['units'] = 'ft'"
expect2 "unknown units 'ft'" --meshes "$tmp/m/meshes" --motion "$tmp/bad.json"
printf '{"skeleton": ' > "$tmp/bad.json"
expect2 "$tmp/bad.json:1:" --meshes "$tmp/m/meshes" --motion "$tmp/bad.json"
expect2 "unknown unit 'inch'" --meshes "$tmp/m/meshes" --motion "$J" --units inch
expect2 "--up must be y or z" --meshes "$tmp/m/meshes" --motion "$J" --up x
expect2 "--motion-up must be y or z" --meshes "$tmp/m/meshes" --motion "$J" --motion-up -z
expect2 "not a .bvh, .glb, .gltf or .json file" --meshes "$tmp/m/meshes" --motion "$tmp/m/meshes/000000.obj"
expect2 "--meshes GLOB_OR_DIR is required" --motion "$J"
set +e
msg=$("$ins" dataset --meshes "$tmp/m/meshes" --motion "$J" --out "$tmp/full" 2>&1)
rc=$?
set -e
[ "$rc" = 2 ] && [ "$(ls "$tmp/full")" = x ] || fail "a non-empty --out: exit $rc ($msg)"
[ -z "$(find "$tmp" -name '*.tmp.*')" ] || fail "temporary directories left: $(find "$tmp" -name '*.tmp.*')"
# An empty directory is fine as --out.
mkdir "$tmp/empty" && "$ins" dataset --meshes "$tmp/m/meshes" --motion "$J" --out "$tmp/empty"
[ -s "$tmp/empty/frames/000003.ply" ] || fail "an empty --out was not filled"

# The worked example of docs/DATASET.md, as written there (between its markers).
mkdir "$tmp/example"
sed -n '/<!-- worked example: begin -->/,/<!-- worked example: end -->/p' "$doc" |
  sed '1,/^```sh$/d; /^```$/,$d' > "$tmp/example/run.sh"
[ "$(wc -l < "$tmp/example/run.sh")" -gt 5 ] || fail "no worked example found in $doc"
(cd "$tmp/example" && PATH="$(dirname "$ins"):$PATH" sh -eu run.sh > out.log 2>&1) ||
  { cat "$tmp/example/out.log"; fail "the worked example of DATASET.md failed"; }
grep -q '"frames": 2, "joints": 3' "$tmp/example/out.log" || fail "the worked example: $(cat "$tmp/example/out.log")"
[ -s "$tmp/example/mine.safetensors" ] || fail "the worked example trained no model"

"$ins" dataset --help | grep -q usage
echo "dataset cli: ok"
