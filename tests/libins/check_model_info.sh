#!/bin/sh
# ins model-info: JSON shape, paper counts within 10% of appendix Table 1, error exits.
set -eu
ins=$1
py=/usr/bin/python3
out=$("$ins" model-info --preset paper --json)
echo "$out"
echo "$out" | "$py" -c '
import json, sys
o = json.load(sys.stdin)
p = o["params"]
want = {"total": 1.80e6, "pin_c": 0.41e6, "pin_d": 0.41e6, "occupancy": 0.46e6, "lbs": 53e3, "bone_encoder": 0.46e6}
bad = [k for k, v in want.items() if abs(p[k] - v) > 0.1 * v]
assert o["preset"] == "paper" and o["variant"] == "ins", o
assert p["total"] == sum(p[k] for k in ("bone_encoder", "pin_c", "pin_d", "lbs", "occupancy"))
if bad:
    sys.exit("parts off Table 1 by more than 10%%: %s" % bad)
'
for v in ins snarf snarf-nc no-siren no-lbsnet no-pins; do
  for p in tiny small paper; do
    "$ins" model-info --preset $p --variant $v --json | "$py" -c '
import json, sys
o = json.load(sys.stdin); p = o["params"]; v = sys.argv[1]
assert all(isinstance(p[k], int) for k in p)
nopins = v in ("snarf", "snarf-nc", "no-pins")
assert (p["pin_c"] == 0) == nopins and (p["pin_d"] == 0) == nopins, (v, p)
assert (p["lbs"] == 0) == (v == "no-lbsnet"), (v, p)
assert (p["bone_encoder"] == 0) == (v in ("snarf-nc", "no-pins")), (v, p)
' $v
  done
done
# user errors: exit 2 with a one-line message
for args in "--preset huge" "--preset paper --variant nope" "--preset paper --bones 0" "--bogus" ""; do
  set +e
  msg=$("$ins" model-info $args 2>&1 >/dev/null); rc=$?
  set -e
  [ "$rc" = 2 ] || { echo "model-info $args: exit $rc, expected 2"; exit 1; }
  [ "$(printf '%s\n' "$msg" | wc -l)" = 1 ] || { echo "model-info $args: not one line: $msg"; exit 1; }
done
"$ins" model-info --help | grep -q usage
echo "model-info: ok"
