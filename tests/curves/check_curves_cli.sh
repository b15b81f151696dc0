#!/bin/sh
# ins curves on hand-written MODEL.eval.csv files: a PNG of the asked size whose pixels show
# each run's line colour; columns found by header name; every user mistake exits 2 with one
# line on stderr and leaves the output as it was.
set -eu
ins=$1
colours=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

cat > "$tmp/a.eval.csv" <<'CSV'
step,seconds,iou_bbox,iou_surface
100,12.5,0.61,0.40
200,25.0,0.72,0.58
300,37.5,0.80,0.71
400,50.0,0.84,0.78
CSV
# columns in another order, one more column, CRLF line ends, a missing value
printf 'iou_surface,step,extra,seconds,iou_bbox\r\n0.30,100,7,20,0.5\r\n0.45,200,7,40,0.6\r\n,300,7,60,0.7\r\n0.62,400,7,80,0.75\r\n' > "$tmp/b.eval.csv"
cat > "$tmp/c.csv" <<'CSV'
step,seconds,iou_bbox,iou_surface
50,5,0.5,0.20
100,10,0.55,0.35
150,15,0.6,0.50
CSV

"$ins" curves --help | grep -q "iou_surface" || fail "--help"
"$ins" --help | grep -q "curves" || fail "ins --help does not list curves"

"$ins" curves --run INS="$tmp/a.safetensors" --run SNARF="$tmp/b.safetensors" --run "$tmp/c.csv" \
  --title "Surface IoU" --out "$tmp/fig.png" --json > "$tmp/out.json"
/usr/bin/python3 - "$tmp/out.json" > "$tmp/hex" <<'PY'
import json, sys
o = json.load(open(sys.argv[1]))
assert o["width"] == 960 and o["height"] == 600 and o["metric"] == "iou_surface" and o["x"] == "seconds", o
names = [r["name"] for r in o["runs"]]
assert names == ["INS", "SNARF", "c"], names
assert [r["rows"] for r in o["runs"]] == [4, 4, 3], o
assert o["runs"][0]["csv"].endswith("a.eval.csv") and abs(o["runs"][0]["last"] - 0.78) < 1e-9, o
assert abs(o["runs"][1]["max"] - 0.62) < 1e-9, o
cols = [r["color"] for r in o["runs"]]
assert len(set(cols)) == 3, cols
print(" ".join(cols))
PY
set -- $(cat "$tmp/hex")
out=$("$colours" "$tmp/fig.png" "$@" ffffff)
echo "fig.png: $out"
set -- $out
[ "$1" = 960 ] && [ "$2" = 600 ] || fail "size $1 x $2"
for n in $3 $4 $5; do [ "$n" -gt 150 ] || fail "a run's colour covers only $n pixels"; done
[ "$6" -gt 300000 ] || fail "mostly white expected, $6 white pixels"

# text people read, in the figure font: the title above the plot (960 x 600: its line box at
# rows 16..44, the plot from row 60), the x-axis title at the bottom, the y-axis title turned at
# the left; a blank title (one space) keeps the layout and leaves its band without ink
set -- $("$colours" "$tmp/fig.png" box=200,14,760,50 nonwhite box=250,552,710,598 nonwhite box=0,150,40,450 nonwhite)
echo "ink: title $3, x title $4, y title $5"
[ "$3" -gt 300 ] || fail "no title ink ($3 pixels)"
[ "$4" -gt 300 ] || fail "no x-axis title ink ($4 pixels)"
[ "$5" -gt 300 ] || fail "no y-axis title ink ($5 pixels)"
"$ins" curves --run INS="$tmp/a.safetensors" --run SNARF="$tmp/b.safetensors" --run "$tmp/c.csv" \
  --title " " --out "$tmp/blank.png"
set -- $("$colours" "$tmp/blank.png" box=200,14,760,50 nonwhite)
[ "$3" = 0 ] || fail "a blank title left $3 pixels of ink in the title's band"

# another size and metric; the x axis in steps
"$ins" curves --run a="$tmp/a.eval.csv" --metric iou_bbox --x step --size 640x400 --out "$tmp/small.png"
set -- $("$colours" "$tmp/small.png")
[ "$1" = 640 ] && [ "$2" = 400 ] || fail "--size 640x400 gave $1 x $2"

# refusals: exit 2, one line naming the problem, the output untouched, no temporary files
cp "$tmp/fig.png" "$tmp/keep.png"
refuse() { # refuse PATTERN ARGS...: ins curves ARGS must fail with status 2 and PATTERN in stderr
  pattern=$1; shift
  set +e
  "$ins" curves "$@" 2> "$tmp/err" > "$tmp/stdout"; rc=$?
  set -e
  [ "$rc" = 2 ] || fail "exit $rc, not 2, for: $* ($(cat "$tmp/err"))"
  [ "$(wc -l < "$tmp/err")" = 1 ] || fail "not one line for: $*: $(cat "$tmp/err")"
  grep -q -- "$pattern" "$tmp/err" || fail "'$pattern' not in: $(cat "$tmp/err")"
  cmp -s "$tmp/fig.png" "$tmp/keep.png" || fail "output changed by: $*"
}
printf 'step,seconds,iou_bbox,iou_surface\n100,1.0,0.5,0.4\n200,abc,0.6,0.5\n' > "$tmp/garbled.csv"
printf 'step,seconds,iou_bbox,iou_surface\n100,1.0,0.5\n' > "$tmp/short.csv"
printf 'step,seconds,iou_bbox,iou_surface\n' > "$tmp/header.csv"
printf 'step,seconds,iou_bbox\n100,1,0.5\n' > "$tmp/nosurface.csv"
printf '\001\002\000\003' > "$tmp/binary.csv"
: > "$tmp/empty.csv"
printf 'step;seconds;iou\n1;2;3\n' > "$tmp/semicolon.csv"
refuse "missing.eval.csv" --run x="$tmp/missing.safetensors" --out "$tmp/fig.png"
refuse "not a number" --run x="$tmp/garbled.csv" --out "$tmp/fig.png"
refuse "line 3" --run x="$tmp/garbled.csv" --out "$tmp/fig.png"
refuse "fields" --run x="$tmp/short.csv" --out "$tmp/fig.png"
refuse "no evaluation rows" --run x="$tmp/header.csv" --out "$tmp/fig.png"
refuse "no column 'iou_surface'" --run x="$tmp/nosurface.csv" --out "$tmp/fig.png"
refuse "NUL" --run x="$tmp/binary.csv" --out "$tmp/fig.png"
refuse "empty" --run x="$tmp/empty.csv" --out "$tmp/fig.png"
refuse "header" --run x="$tmp/semicolon.csv" --out "$tmp/fig.png"
refuse "no column 'iou_surfce'" --run x="$tmp/a.eval.csv" --metric iou_surfce --out "$tmp/fig.png"
refuse "not a metric" --run x="$tmp/a.eval.csv" --metric seconds --out "$tmp/fig.png"
refuse "--x" --run x="$tmp/a.eval.csv" --x minutes --out "$tmp/fig.png"
refuse "--size" --run x="$tmp/a.eval.csv" --size 10x10 --out "$tmp/fig.png"
refuse ".png" --run x="$tmp/a.eval.csv" --out "$tmp/fig.jpg"
refuse "--out" --run x="$tmp/a.eval.csv"
refuse "--run" --out "$tmp/fig.png"
refuse "NAME=" --run "=$tmp/a.eval.csv" --out "$tmp/fig.png"
refuse "named 'x'" --run x="$tmp/a.eval.csv" --run x="$tmp/c.csv" --out "$tmp/fig.png"
refuse "unknown" --run x="$tmp/a.eval.csv" --bogus --out "$tmp/fig.png"
# a bad run after good ones still writes nothing
refuse "not a number" --run a="$tmp/a.eval.csv" --run x="$tmp/garbled.csv" --out "$tmp/new.png"
[ ! -e "$tmp/new.png" ] || fail "a failed run left new.png"
if ls "$tmp" | grep -q '\.tmp\.'; then fail "temporary files left: $(ls "$tmp")"; fi
echo "ok"
