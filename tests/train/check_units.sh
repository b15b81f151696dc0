#!/bin/sh
# A dataset in centimetres trains to the same model as the same dataset in metres: ins train
# normalises coordinates from the body's size (docs/DESIGN.md, "Coordinates").
set -eu
ins=$1
here=$(dirname "$0")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$ins" synth --character limb --motion bend:0:60 --frames 6 --seed 1 --out "$tmp/m"
/usr/bin/python3 "$here/scale_dataset.py" "$tmp/m" "$tmp/cm" 100
for u in m cm; do
  "$ins" train --data "$tmp/$u" --preset tiny --steps 200 --frame-points 20000 --out "$tmp/$u.safetensors" > /dev/null
  "$ins" eval --model "$tmp/$u.safetensors" --data "$tmp/$u" --points 10000 --res 0 --json > "$tmp/$u.json"
done
/usr/bin/python3 - "$tmp" <<'PY'
import csv, json, sys
d = sys.argv[1]
loss = {u: [float(r["loss"]) for r in csv.DictReader(open("%s/%s.csv" % (d, u)))] for u in ("m", "cm")}
ev = {u: json.load(open("%s/%s.json" % (d, u))) for u in ("m", "cm")}
late = {u: sum(v[-50:]) / 50 for u, v in loss.items()}
print("loss at step 1: m %.5f cm %.5f; mean of the last 50 steps: m %.5f cm %.5f" % (
    loss["m"][0], loss["cm"][0], late["m"], late["cm"]))
for k in ("iou_bbox", "iou_surface", "skin_agreement"):
    print("%s: m %.4f cm %.4f" % (k, ev["m"][k], ev["cm"][k]))
assert len(loss["m"]) == len(loss["cm"]) == 200
# The two runs see the same points, but sample/ labels a few near-surface points of the
# scaled meshes differently (27 of 20000 on this limb), so their trajectories drift apart
# by rounding-sized amounts; without the normalisation they would have nothing in common
# (the networks would see inputs 100 times larger).
assert abs(loss["m"][0] - loss["cm"][0]) < 0.01 * loss["m"][0], "different first step"
assert abs(late["m"] - late["cm"]) < 0.03 * late["m"], "the centimetre run trained differently"
for k in ("iou_bbox", "iou_surface", "skin_agreement"):
    assert abs(ev["m"][k] - ev["cm"][k]) < 0.05, k
PY
