#!/bin/bash
# Frame-parallel compare (docs/SCALING.md): an INS model, a SNARF-style model and lbs on
# 2 and 3 ranks give the folder of one process: report.json the same but for its measured
# times, every chart but the seconds' and the contact sheet the same bytes, report.md the
# same but for its times. The evaluation's sample caches are made anew by the ranks each
# time. The same for a dataset of scans (no correspondence); an empty model is refused
# once; a frame that fails on a rank other than 0 ends the job with one process's one-line
# error, said once, and no folder.
# usage: check_mpi_compare.sh INS MAKE_TOY_DATASET
set -euo pipefail
ins=$1
make_toy=$2
. "$(dirname "$0")/mpi_env.sh" "$ins"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "mpi_compare: $*"; exit 1; }
# 5 frames: uneven shares on 2 and 3 ranks; the sheet's columns are frames 0, 1, 2 and 4
/usr/bin/python3 "$make_toy" "$tmp/toy" 5 >/dev/null
t=(train --data "$tmp/toy" --preset tiny --frame-points 3000)
ranks 2 "$ins" "${t[@]}" --steps 60 --out "$tmp/ins.safetensors" >/dev/null
ranks 2 "$ins" "${t[@]}" --variant snarf --steps 150 --out "$tmp/snarf.safetensors" >/dev/null
c=(compare --data "$tmp/toy" --models "ins=$tmp/ins.safetensors,snarf=$tmp/snarf.safetensors,lbs=lbs" --res 16
   --points 4000)
rm -rf "$tmp/toy/cache"
"$ins" "${c[@]}" --out "$tmp/cmp-1" --json >"$tmp/cmp-1.json"
for n in 2 3; do
  rm -rf "$tmp/toy/cache"
  ranks $n "$ins" "${c[@]}" --out "$tmp/cmp-$n" --json >"$tmp/cmp-$n.json" || fail "$n ranks: exit $?"
  /usr/bin/python3 - "$tmp/cmp-1" "$tmp/cmp-$n" "$tmp/cmp-$n.json" <<'PY' || fail "$n ranks: the reports differ"
import json, re, sys
one, many, out = sys.argv[1:4]
def untimed(path):
    r = json.load(open(path))
    for m in r["methods"].values():
        del m["seconds_per_frame"]
    del r["extract_seconds"]
    return r
a, b = untimed(one + "/report.json"), untimed(many + "/report.json")
if a != b:
    sys.exit("report.json: one process %s, ranks %s" % (json.dumps(a), json.dumps(b)))
if json.load(open(out)) != json.load(open(many + "/report.json")):
    sys.exit("the --json output is not report.json")
for m in a["methods"].values():  # something to compare: finite measures
    assert all(v is not None for v in m.values()), a
def md(path):  # the times masked: the seconds column and the extraction's time
    t = open(path).read()
    t = re.sub(r"extracted once in [0-9.]+ s", "extracted once in T s", t)
    rows = []
    for line in t.split("\n"):
        cells = line.split(" | ")
        if line.startswith("| ") and len(cells) == 8:
            cells[6] = "T"
        rows.append(" | ".join(cells))
    return "\n".join(rows)
if md(one + "/report.md") != md(many + "/report.md"):
    sys.exit("report.md differs but for its times")
PY
  for f in "$tmp/cmp-1"/*.png; do
    [ "$(basename "$f")" = seconds_per_frame.png ] && continue
    cmp -s "$f" "$tmp/cmp-$n/$(basename "$f")" || fail "$n ranks: $(basename "$f") differs from one process's"
  done
  [ "$(ls "$tmp/cmp-1")" = "$(ls "$tmp/cmp-$n")" ] || fail "$n ranks: other files: $(ls "$tmp/cmp-$n")"
  # report.html's player: each frame's meshes written by the rank that made the frame
  if [ -d "$tmp/cmp-1/player" ]; then
    diff -r -q "$tmp/cmp-1/player" "$tmp/cmp-$n/player" >/dev/null || fail "$n ranks: the player's frame files differ"
  fi
  [ "$(ls "$tmp/toy/cache" | wc -l)" = 5 ] || fail "$n ranks: the evaluation caches: $(ls "$tmp/toy/cache")"
done
ls "$tmp" | grep -q 'tmp-' && fail "a temporary folder was left: $(ls "$tmp")"
echo "mpi_compare: 2 and 3 ranks: the files of one process (but for the measured times)"

# a dataset of scans (not in correspondence: no correspondence or jitter to gather)
cp -r "$tmp/toy" "$tmp/scans"
/usr/bin/python3 - "$tmp/scans/dataset.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["correspondence"] = False; json.dump(d, open(sys.argv[1], "w"))
PY
s=(compare --data "$tmp/scans" --models "ins=$tmp/ins.safetensors" --res 16 --points 4000)
"$ins" "${s[@]}" --out "$tmp/scans-1" >/dev/null
ranks 2 "$ins" "${s[@]}" --out "$tmp/scans-2" >/dev/null
/usr/bin/python3 - "$tmp/scans-1/report.json" "$tmp/scans-2/report.json" <<'PY' || fail "scans on 2 ranks: the reports differ"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for r in (a, b):
    del r["extract_seconds"], r["methods"]["ins"]["seconds_per_frame"]
assert a["methods"]["ins"]["corr_error"] is None and "correspondence" in a["corr_error_reason"]["ins"], a
assert a == b, (a, b)
PY
cmp -s "$tmp/scans-1/contact_sheet.png" "$tmp/scans-2/contact_sheet.png" || fail "scans on 2 ranks: the contact sheet differs"

# a model with no surface (its occupancy's last bias far outside): refused by every rank,
# said once (rank 0), no folder
/usr/bin/python3 "$(dirname "$0")/../common/empty_model.py" "$tmp/ins.safetensors" "$tmp/empty.safetensors"
set +e
ranks 2 "$ins" compare --data "$tmp/toy" --models "e=$tmp/empty.safetensors" --res 16 --out "$tmp/none" 2>"$tmp/err-e"
rc=$?
set -e
[ $rc != 0 ] && [ "$(grep -c "no surface in the dataset's box" "$tmp/err-e")" = 1 ] && [ ! -e "$tmp/none" ] ||
  fail "an empty model on 2 ranks: exit $rc: $(cat "$tmp/err-e")"
echo "mpi_compare: scans, and an empty model refused, on 2 ranks"

# frame 3 unreadable: on rank 1 of 2 (the 4th listed frame), not on the contact sheet
echo "ply broken" >"$tmp/toy/frames/000003.ply"
set +e
"$ins" "${c[@]}" --out "$tmp/bad-1" 2>"$tmp/err-1"
rc1=$?
ranks 2 "$ins" "${c[@]}" --out "$tmp/bad-2" 2>"$tmp/err-2"
rc2=$?
set -e
[ $rc1 = 2 ] && [ "$(wc -l <"$tmp/err-1")" = 1 ] || fail "one process, a broken frame: exit $rc1: $(cat "$tmp/err-1")"
[ $rc2 != 0 ] || fail "2 ranks, a broken frame: exit 0"
[ "$(grep -cxF "$(cat "$tmp/err-1")" "$tmp/err-2")" = 1 ] ||
  fail "2 ranks, a broken frame: not one process's error, once: $(cat "$tmp/err-2")"
[ ! -e "$tmp/bad-1" ] && [ ! -e "$tmp/bad-2" ] || fail "a failed compare left its folder"
ls "$tmp" | grep -q 'tmp-' && fail "a failed compare left a temporary folder: $(ls "$tmp")"
echo "mpi_compare: a frame failing on rank 1: one process's error, no folder"
