#!/bin/sh
# ins demo --until and --resume: a demo stopped after a stage, or in the middle of a training
# with a checkpoint, goes on to the same model bytes as a training that never stopped; a
# finished stage is not run again; a resume that cannot be right is refused in one line.
set -eu
ins=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
d=$tmp/demo

# --progress goes to every stage (synth and eval once refused it: issue 16)
"$ins" demo --quick --steps 2 --until synth --progress --out "$d" > "$tmp/out" 2> "$tmp/err"
grep -q "stopped after 'synth'" "$tmp/out" || { echo "no stop message: $(cat "$tmp/out")"; exit 1; }
[ -d "$d/train" ] && [ -d "$d/test-kick" ] && [ ! -e "$d/ins.safetensors" ] || { echo "--until synth ran further"; exit 1; }
[ -e "$d/logs/synth-train.txt" ] && [ ! -e "$d/logs/synth-train.txt.part" ] || { echo "synth left no log"; exit 1; }

# INS stopped after a checkpoint at step 1 (what a kill leaves), and the run that never stopped
"$ins" train --data "$d/train" --preset small --steps 1 --out "$d/ins.safetensors" 2> /dev/null
"$ins" train --data "$d/train" --preset small --steps 2 --out "$tmp/straight.safetensors" 2> /dev/null

"$ins" demo --quick --steps 2 --until train --resume --progress --out "$d" > "$tmp/out" 2> "$tmp/err"
grep -q "step 2/2" "$tmp/err" || { echo "no training progress with --progress: $(cat "$tmp/err")"; exit 1; }
grep -q "synthesising the training motions.*done before, kept" "$tmp/err" || { echo "synth ran again: $(cat "$tmp/err")"; exit 1; }
grep -q "training INS (small preset) (going on from its checkpoint)" "$tmp/err" || { echo "INS not resumed: $(cat "$tmp/err")"; exit 1; }
cmp "$d/ins.safetensors" "$tmp/straight.safetensors" || { echo "the resumed INS differs from the straight run"; exit 1; }
/usr/bin/python3 -c 'import json,sys; o=json.load(open(sys.argv[1])); assert o["step"] == 2, o' "$d/logs/train-ins.json"
[ -s "$d/snarf.safetensors" ] && [ -s "$d/logs/train-snarf.json" ] || { echo "SNARF not trained"; exit 1; }

# everything asked is done: nothing runs, nothing changes
before=$(cksum < "$d/snarf.safetensors")
"$ins" demo --quick --steps 2 --until train --resume --out "$d" > /dev/null 2> "$tmp/err"
[ "$(grep -c "done before, kept" "$tmp/err")" = 4 ] && [ "$(cksum < "$d/snarf.safetensors")" = "$before" ] \
  || { echo "a finished stage ran again: $(cat "$tmp/err")"; exit 1; }

# one stage further, with progress: the evaluation on the unseen kick
"$ins" demo --quick --steps 2 --until eval --resume --progress --out "$d" > /dev/null 2> "$tmp/err" \
  || { echo "--until eval: $(cat "$tmp/err")"; exit 1; }
/usr/bin/python3 -c 'import json,sys; o=json.load(open(sys.argv[1])); assert o["frames"] == [0, 1, 2, 3], o' \
  "$d/logs/eval-kick.json"

# refusals: one line, exit 2, nothing touched
refuse() {
  set +e
  msg=$("$ins" demo "$@" 2>&1 >/dev/null); rc=$?
  set -e
  [ "$rc" = 2 ] && [ "$(printf '%s\n' "$msg" | wc -l)" = 1 ] || { echo "demo $*: exit $rc: $msg"; exit 1; }
  echo "ok: $msg"
}
refuse --resume --steps 2 --until train --out "$d"                  # not the first run's --quick
refuse --quick --resume --steps 3 --until train --out "$d"          # not its --steps
refuse --quick --resume --out "$tmp/nowhere"
mkdir "$tmp/other" && touch "$tmp/other/x"
refuse --quick --resume --out "$tmp/other"                          # not a demo
refuse --quick --until everything --out "$tmp/new"
refuse --quick --steps 0 --out "$tmp/new"
rm "$d/logs/synth-kick.txt"                                         # output there, its log not
set +e
"$ins" demo --quick --steps 2 --until train --resume --out "$d" > /dev/null 2> "$tmp/err"; rc=$?
set -e
[ "$rc" = 2 ] && tail -n 1 "$tmp/err" | grep -q "test-kick was written but its stage .* has no log" \
  || { echo "a stage's output without its log: exit $rc: $(cat "$tmp/err")"; exit 1; }
[ "$(cksum < "$d/snarf.safetensors")" = "$before" ] || { echo "a refused resume changed the model"; exit 1; }
echo "demo resume: ok"
