#!/bin/sh
# ins snarf-extract and ins compare end to end on a toy dataset with tiny models: closed
# per-frame meshes in glb files, every report file with finite values, refusals.
set -eu
ins=$1
here=$(dirname "$0")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 "$here/../train/make_toy_dataset.py" "$tmp/data" 3
"$ins" train --data "$tmp/data" --preset tiny --variant snarf --steps 150 --out "$tmp/snarf.safetensors" > /dev/null
"$ins" train --data "$tmp/data" --preset tiny --steps 60 --out "$tmp/ins.safetensors" > /dev/null

# the per-frame baseline: one closed, coloured glb per frame
"$ins" snarf-extract --model "$tmp/snarf.safetensors" --motion data --data "$tmp/data" --res 24 --out "$tmp/seq" --json > "$tmp/s.json"
/usr/bin/python3 "$here/check_glb_frames.py" "$tmp/s.json" "$tmp/seq" 3
# an INS model works too, and a second run replaces the first output
"$ins" snarf-extract --model "$tmp/ins.safetensors" --motion data --data "$tmp/data" --frames 2 --res 16 --out "$tmp/seq" --json > "$tmp/s2.json"
/usr/bin/python3 "$here/check_glb_frames.py" "$tmp/s2.json" "$tmp/seq" 2
# colours from a canonical mesh file: a .glb (here one of the frames) and a .ply
cp "$tmp/seq/frame_000000.glb" "$tmp/canon.glb"
"$ins" snarf-extract --model "$tmp/ins.safetensors" --motion data --data "$tmp/data" --frames 1 --res 16 --mesh "$tmp/canon.glb" --out "$tmp/seq_glb" --json > "$tmp/s3.json"
/usr/bin/python3 "$here/check_glb_frames.py" "$tmp/s3.json" "$tmp/seq_glb" 1
"$ins" snarf-extract --model "$tmp/ins.safetensors" --motion data --data "$tmp/data" --frames 1 --res 16 --mesh "$tmp/data/rest/mesh.ply" --out "$tmp/seq_ply" --json > "$tmp/s4.json"
/usr/bin/python3 "$here/check_glb_frames.py" "$tmp/s4.json" "$tmp/seq_ply" 1
if ls "$tmp" | grep -q 'tmp-\|old-'; then echo "temporary folders left behind:"; ls "$tmp"; exit 1; fi

# refusals: exit 2, one line, nothing written
echo keep > "$tmp/file"
for args in "--res 24 --out $tmp/file" "--out $tmp/x" "--res 4 --out $tmp/x" "--res 24 --out $tmp/x --bogus"; do
  set +e
  "$ins" snarf-extract --model "$tmp/snarf.safetensors" --motion data --data "$tmp/data" $args 2> "$tmp/err"; rc=$?
  set -e
  [ "$rc" = 2 ] && [ "$(wc -l < "$tmp/err")" = 1 ] || { echo "snarf-extract $args: exit $rc: $(cat "$tmp/err")"; exit 1; }
done
[ "$(cat "$tmp/file")" = keep ] && [ ! -e "$tmp/x" ] || { echo "a refused run wrote output"; exit 1; }
set +e
"$ins" compare --data "$tmp/data" --models "a=$tmp/ins.safetensors,a=lbs" --res 16 --out "$tmp/x" 2> "$tmp/err"; rc=$?
set -e
[ "$rc" = 2 ] && [ ! -e "$tmp/x" ] || { echo "compare with repeated names: exit $rc"; exit 1; }

# the comparison: every file, the contract's keys, finite values
"$ins" compare --data "$tmp/data" --models "ins=$tmp/ins.safetensors,snarf=$tmp/snarf.safetensors,lbs=lbs" \
  --res 24 --points 20000 --out "$tmp/cmp" --json > "$tmp/c.json"
for f in report.md report.json contact_sheet.png iou_bbox.png iou_surface.png corr_error.png jitter.png \
         seconds_per_frame.png vertices_per_frame.png; do
  [ -s "$tmp/cmp/$f" ] || { echo "compare wrote no $f"; exit 1; }
done
/usr/bin/python3 - "$tmp/c.json" "$tmp/cmp/report.json" "$tmp/cmp/contact_sheet.png" <<'PY'
import json, math, struct, sys
out, rep = (json.load(open(p)) for p in sys.argv[1:3])
assert out == rep, "stdout JSON differs from report.json"
keys = {"iou_bbox", "iou_surface", "corr_error", "jitter", "seconds_per_frame", "vertices_per_frame"}
assert set(rep["methods"]) == {"ins", "snarf", "lbs"}, rep["methods"].keys()
for name, m in rep["methods"].items():
    assert set(m) == keys, (name, m.keys())
    for k, v in m.items():
        assert isinstance(v, (int, float)) and math.isfinite(v), (name, k, v)
    assert 0 <= m["iou_bbox"] <= 1 and 0 <= m["iou_surface"] <= 1 and m["vertices_per_frame"] > 50, (name, m)
    assert m["corr_error"] >= 0 and m["jitter"] >= 0 and m["seconds_per_frame"] > 0, (name, m)
# the toy dataset is LBS of its rest mesh with its skin weights: the LBS method is exact
lbs = rep["methods"]["lbs"]
assert lbs["iou_surface"] > 0.95 and lbs["corr_error"] < 1e-4 and lbs["jitter"] < 1e-4, lbs
# trained models are far from perfect but not from the body
for name in ("ins", "snarf"):
    assert rep["methods"][name]["corr_error"] < 0.2 and rep["methods"][name]["iou_bbox"] > 0.2, rep["methods"][name]
png = open(sys.argv[3], "rb").read()
w, h = struct.unpack(">II", png[16:24])
assert png[:8] == b"\x89PNG\r\n\x1a\n" and w == 120 + 3 * 200 and h == 28 + 4 * 200, (w, h)
print("compare:", json.dumps(rep["methods"]))
PY
grep -q "| lbs |" "$tmp/cmp/report.md" || { echo "report.md lacks the table"; exit 1; }

# a model with no surface anywhere (its occupancy's last bias pushed far outside): one-line
# error, exit 2, nothing written; frames without a surface otherwise are counted, not fatal
/usr/bin/python3 "$here/../common/empty_model.py" "$tmp/ins.safetensors" "$tmp/empty.safetensors"
set +e
"$ins" snarf-extract --model "$tmp/empty.safetensors" --motion data --data "$tmp/data" --frames 2 --res 16 --out "$tmp/none" 2> "$tmp/err"; rc=$?
set -e
[ "$rc" = 2 ] && [ "$(wc -l < "$tmp/err")" = 1 ] && [ ! -e "$tmp/none" ] || { echo "snarf-extract of an empty model: exit $rc: $(cat "$tmp/err")"; exit 1; }
grep -q "no surface in any frame" "$tmp/err" || { echo "snarf-extract of an empty model: $(cat "$tmp/err")"; exit 1; }
grep -q '"empty_frames": \[\]' "$tmp/s.json" || { echo "snarf-extract --json lacks empty_frames: $(cat "$tmp/s.json")"; exit 1; }

# a dataset of scans: no skin weights, not in correspondence; extract --data and compare work,
# corr_error is null with its reason
cp -r "$tmp/data" "$tmp/scans"
rm -f "$tmp/scans/rest/skin.safetensors"
/usr/bin/python3 - "$tmp/scans/dataset.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["correspondence"] = False; json.dump(d, open(sys.argv[1], "w"))
PY
"$ins" extract --model "$tmp/ins.safetensors" --data "$tmp/scans" --res 16 --out "$tmp/scan-canon.ply" > /dev/null
"$ins" compare --data "$tmp/scans" --models "ins=$tmp/ins.safetensors" --frames 0,1 --res 16 --points 5000 \
  --out "$tmp/cmp-scans" --json > "$tmp/cs.json"
/usr/bin/python3 - "$tmp/cs.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
m = r["methods"]["ins"]
assert m["corr_error"] is None and m["jitter"] is None, m
assert "correspondence" in r["corr_error_reason"]["ins"], r["corr_error_reason"]
assert 0 <= m["iou_bbox"] <= 1, m
PY
echo "baseline cli: ok"
