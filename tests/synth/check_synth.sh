#!/bin/sh
# ins synth from the command line: a small dataset, then user errors (exit 2, one line).
set -eu
ins=$1
bvh=${2:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$ins" synth --character procedural --motion twist --frames 3 --deform dqs --out "$tmp/ok"
for f in dataset.json poses.safetensors frames/000000.ply frames/000002.ply rest/mesh.ply rest/skin.safetensors; do
  [ -s "$tmp/ok/$f" ] || { echo "synth: $f missing"; exit 1; }
done
[ ! -e "$tmp/ok/frames/000003.ply" ] || { echo "synth: one frame too many"; exit 1; }
grep -q '"format": "ins-dataset-1"' "$tmp/ok/dataset.json"
# --out with a trailing slash makes the directory too.
"$ins" synth --character limb --motion bend --frames 1 --out "$tmp/slash/"
[ -s "$tmp/slash/frames/000000.ply" ] || { echo "synth: --out DIR/ wrote nothing"; exit 1; }
[ -z "$(find "$tmp/ok" -name "*.tmp.*")" ] || { echo "synth: temporary files left"; exit 1; }
# The skirt, the texture and its UVs.
"$ins" synth --motion kick --frames 2 --cloth skirt --out "$tmp/skirt"
grep -q '"cloth": "skirt"' "$tmp/skirt/dataset.json"
head -c 8 "$tmp/skirt/rest/texture.png" | od -An -c | grep -q 'P   N   G' || { echo "synth: texture.png is not a PNG"; exit 1; }
grep -q '"uv"' "$tmp/skirt/rest/skin.safetensors" || { echo "synth: no uv in skin.safetensors"; exit 1; }

# The limb: bend angles in a range, joined with random poses, DQS; readable by the trainer.
"$ins" synth --character limb --motion bend:0:60 --frames 4 --seed 3 --out "$tmp/limb"
grep -q '"character": "limb"' "$tmp/limb/dataset.json"
grep -q '"Middle"' "$tmp/limb/dataset.json"
grep -q '"uv"' "$tmp/limb/rest/skin.safetensors" || { echo "synth: no uv in the limb's skin.safetensors"; exit 1; }
[ -s "$tmp/limb/rest/texture.png" ] && [ -s "$tmp/limb/frames/000003.ply" ]
"$ins" synth --character limb --motion bend:60:90+random --frames 3 --deform dqs --out "$tmp/limb2"
grep -q '"frames": 6' "$tmp/limb2/dataset.json"
"$ins" train --data "$tmp/limb" --preset tiny --steps 2 --out "$tmp/limb.safetensors" > "$tmp/train.log" 2>&1 ||
  { cat "$tmp/train.log"; echo "synth: ins train failed on the limb dataset"; exit 1; }
[ -s "$tmp/limb.safetensors" ]

# A BVH with a NaN in its first frame line.
awk 'f==1 {sub(/^[^ ]+/, "nan"); f=2} /^Frame Time/ {f=1} {print}' <<'BVH' > "$tmp/nan.bvh"
HIERARCHY
ROOT Hips
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
	End Site
	{
		OFFSET 0 1 0
	}
}
MOTION
Frames: 1
Frame Time: 0.033
0 0 0 0 0 0
BVH
mkdir "$tmp/full" && touch "$tmp/full/x"
expect2() {
  set +e
  msg=$("$ins" synth "$@" 2>&1 >/dev/null); rc=$?
  set -e
  [ "$rc" = 2 ] || { echo "synth $*: exit $rc, expected 2 ($msg)"; exit 1; }
  [ "$(printf '%s\n' "$msg" | wc -l)" = 1 ] || { echo "synth $*: not one line: $msg"; exit 1; }
  echo "ok: $msg"
}
expect2 --motion moonwalk --frames 2 --out "$tmp/a"
expect2 --motion walk --frames 0 --out "$tmp/b"
expect2 --motion "$tmp/nan.bvh" --frames 1 --out "$tmp/c"
grep -v "^nan" "$tmp/nan.bvh" > "$tmp/one.bvh" && echo "0 0 0 0 0 0" >> "$tmp/one.bvh"
expect2 --motion "$tmp/one.bvh" --frames 1 --out "$tmp/c"  # another skeleton
expect2 --motion walk --frames 2 --out "$tmp/full"
expect2 --motion walk --frames 2 --deform blend --out "$tmp/d"
expect2 --motion walk --frames 2 --cloth cape --out "$tmp/e"
expect2 --character "$tmp/nan.bvh" --motion walk --frames 2 --cloth skirt --out "$tmp/e"  # skirt: procedural only
expect2 --motion walk --frames 2
expect2 --bogus
expect2 --character limb --motion walk --frames 2 --out "$tmp/g"      # a CMU motion on the limb
expect2 --character limb --motion bend:60:30 --frames 2 --out "$tmp/g"
expect2 --character limb --motion bend --cloth skirt --frames 2 --out "$tmp/g"
expect2 --motion bend --frames 2 --out "$tmp/g"                       # bend: the limb only
[ ! -e "$tmp/g" ] || { echo "synth: a refused limb run left $tmp/g"; exit 1; }
if [ -n "$bvh" ] && [ -r "$bvh" ]; then
  "$ins" synth --motion "$bvh" --frames 3 --out "$tmp/bvh"
  [ -s "$tmp/bvh/frames/000002.ply" ]
else
  echo "skipped the BVH run: ${bvh:-no clip given} is absent"
fi
# Motions joined by '+' play one after the other: walk's frames, then squat's.
"$ins" synth --motion walk+squat --frames 3 --out "$tmp/joined"
grep -q '"frames": 6' "$tmp/joined/dataset.json"
"$ins" synth --motion walk --frames 3 --out "$tmp/walk3"
cmp "$tmp/joined/frames/000002.ply" "$tmp/walk3/frames/000002.ply"
! cmp -s "$tmp/joined/frames/000003.ply" "$tmp/walk3/frames/000000.ply"
expect2 --motion walk+moonwalk --frames 2 --out "$tmp/f"
[ ! -e "$tmp/a" ] && [ ! -e "$tmp/b" ] && [ ! -e "$tmp/f" ]
"$ins" synth --help | grep -q usage
echo "synth cli: ok"
