#!/bin/sh
# Learning from posed meshes alone (no skin weights): a three-bone limb whose joints bend
# differently, trained with the tiny preset, judged on bend angles it never saw.
#  - the learned LBS weights pick the right bone on >= 90% of the rest surface;
#  - IoU on unseen angles (60-90 degrees; training saw 0-60) clears 0.6 on both point sets;
#  - the bootstrap makes a measurable difference early on (300 steps, on vs off: bbox IoU);
#  - the snarf variant, trained the same way, has a surface in every unseen frame.
# Every number is deterministic (same bits for any thread count); the margins leave room
# for another BLAS kernel's rounding.
set -eu
ins=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$ins" synth --character limb --motion bend:0:60 --frames 12 --seed 1 --out "$tmp/train"
"$ins" synth --character limb --motion bend:60:90 --frames 6 --seed 2 --out "$tmp/unseen"
train() { "$ins" train --data "$tmp/train" --preset tiny --frame-points 20000 "$@" > /dev/null; }
measure() { "$ins" eval --model "$1" --data "$tmp/unseen" --points 10000 --res "$2" --json > "$3"; }

train --steps 300 --out "$tmp/boot.safetensors"
train --steps 300 --bootstrap-steps 0 --out "$tmp/noboot.safetensors"
measure "$tmp/boot.safetensors" 0 "$tmp/boot300.json"
measure "$tmp/noboot.safetensors" 0 "$tmp/noboot300.json"
train --steps 2000 --resume --out "$tmp/boot.safetensors"
measure "$tmp/boot.safetensors" 0 "$tmp/boot.json"
train --variant snarf --steps 1000 --out "$tmp/snarf.safetensors"
measure "$tmp/snarf.safetensors" 24 "$tmp/snarf.json"

/usr/bin/python3 - "$tmp" <<'PY'
import json, sys
d = sys.argv[1]
r = {k: json.load(open("%s/%s.json" % (d, k))) for k in ("boot300", "noboot300", "boot", "snarf")}
for k, o in r.items():
    print("%-9s iou_bbox %.3f iou_surface %.3f skin_agreement %.3f empty_frames %s" % (
        k, o["iou_bbox"], o["iou_surface"], o["skin_agreement"], o["empty_frames"]))
b, n, f, s = r["boot300"], r["noboot300"], r["boot"], r["snarf"]
assert f["skin_agreement"] >= 0.9, "learned skin weights pick the right bone on too little of the surface"
assert f["iou_surface"] >= 0.6 and f["iou_bbox"] >= 0.6, "IoU on unseen bend angles below 0.6"
# with the nearest-bone rule the limb's three bones are told apart by 300 steps either way
# (skin 0.90 both); the bootstrap's occupancy along the bones is what leads (bbox +0.11)
assert b["iou_bbox"] - n["iou_bbox"] >= 0.05 and b["skin_agreement"] >= n["skin_agreement"] - 0.01, \
    "the bootstrap made no measurable difference at 300 steps"
assert s["empty_frames"] == 0 and all(v and v > 0 for v in s["per_frame"]["vertices"]), \
    "snarf has a frame without a surface"
assert s["iou_bbox"] > 0.3, "snarf learned no shape"
PY
