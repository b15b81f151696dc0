#!/bin/sh
# Issue 14's "identity PINs on pure LBS data: the rig within 1 mm on every frame", from the
# command line: a dataset skinned by linear blend skinning with at most 4 bones a vertex
# (`ins synth --deform lbs`), a no-pins model whose LBS network is fitted to its skin
# (`--init-lbs-from-skin`), its rig exported over a kick without correctives: every frame's
# worst vertex within 1 mm of the INS repose (the rig's 4 influences against the network's
# softmax over all 31 bones, which leaks weight past 4 near the joints).
# Usage: check_rig_lbs.sh INS
set -eu
ins=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_rig_lbs: $*"; exit 1; }

"$ins" synth --character procedural --motion walk --frames 6 --deform lbs --cells 48 --out "$tmp/data" > /dev/null
# One training step: the model is the fitted LBS network with identity PINs.
"$ins" train --data "$tmp/data" --preset tiny --variant no-pins --steps 1 --init-lbs-from-skin \
  --bootstrap-steps 0 --frame-points 2000 --out "$tmp/model.safetensors" > /dev/null
# The dataset's rest mesh is the canonical mesh: no PINs, so canonical space is rest space.
"$ins" export --model "$tmp/model.safetensors" --mesh "$tmp/data/rest/mesh.ply" --data "$tmp/data" \
  --motion kick --frames 48 --format rig-glb --correctives 0 --out "$tmp/rig.glb" --json > "$tmp/rig.json"

/usr/bin/python3 - "$tmp/rig.json" <<'PY' || fail "the rig is not within 1 mm of the INS repose"
import json, sys
r = json.load(open(sys.argv[1]))
e = r['error_mm']['motion']
worst = e['per_frame']['max']
print('rig of %d vertices over the kick: mean %.4f mm, worst vertex %.4f mm (frame %d); unseen poses: mean %.4f, max %.3f mm'
      % (r['vertices'], e['mean'], max(worst), worst.index(max(worst)), r['error_mm']['unseen']['mean'],
         r['error_mm']['unseen']['max']))
if r['targets'] != 0 or 'mean_corrected' in e:
    print('correctives in a rig asked for none'); sys.exit(1)
if len(worst) != 48 or r['frames'] != 48:
    print('frames: %d' % len(worst)); sys.exit(1)
bad = [(f, m) for f, m in enumerate(worst) if not m <= 1.0]
if bad:
    print('frames over 1 mm: %s' % bad[:8]); sys.exit(1)
PY
