#!/usr/bin/env bash
# Every kind of .glb ins writes must pass the Khronos glTF validator with 0 errors and
# 0 warnings (infos allowed):
#     check_gltf_validator.sh GLTF_WRITE_SAMPLES VALIDATOR_DIR
# GLTF_WRITE_SAMPLES writes one file of each kind (static textured, plain, 32-bit
# indices, Draco, animated STEP/LINEAR with 60 morph targets, VAT narrow and wrapped into
# rows, static and Draco frames whose texture is a URI beside them); VALIDATOR_DIR is
# tools/validator, whose node_modules scripts/install-deps.sh installs. A broken file
# must fail, or the check would be checking nothing.
set -euo pipefail

samples=${1:?usage: check_gltf_validator.sh GLTF_WRITE_SAMPLES VALIDATOR_DIR}
validator=${2:?usage: check_gltf_validator.sh GLTF_WRITE_SAMPLES VALIDATOR_DIR}

if ! command -v node >/dev/null; then
  echo "check_gltf_validator: node is missing; run scripts/install-deps.sh (as root)" >&2
  exit 1
fi
if [[ ! -f "$validator/node_modules/gltf-validator/package.json" ]]; then
  echo "check_gltf_validator: $validator/node_modules is missing; run scripts/install-deps.sh" \
       "(it runs npm ci --prefix tools/validator)" >&2
  exit 1
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/ins-gltf-validator.XXXXXX")
trap 'rm -rf "$work"' EXIT

"$samples" "$work"
files=("$work"/*.glb)
if ((${#files[@]} < 13)); then
  echo "check_gltf_validator: expected 13 sample files, got ${#files[@]}" >&2
  exit 1
fi
node "$validator/validate.js" "${files[@]}"

# Negative controls: a GLB whose POSITION min/max were tampered with, and a truncated
# one, must be refused.
broken="$work/broken"
mkdir "$broken"
python3 - "$work/static_plain.glb" "$broken/bad_bounds.glb" <<'PY'
import json, struct, sys
data = bytearray(open(sys.argv[1], 'rb').read())
length = struct.unpack_from('<I', data, 12)[0]
gltf = json.loads(data[20:20 + length].decode())
accessor = gltf['accessors'][gltf['meshes'][0]['primitives'][0]['attributes']['POSITION']]
accessor['max'][0] += 1.0
text = json.dumps(gltf, separators=(',', ':')).encode()
text += b' ' * (-len(text) % 4)
out = data[:12] + struct.pack('<I', len(text)) + b'JSON' + text + data[20 + length:]
struct.pack_into('<I', out, 8, len(out))
open(sys.argv[2], 'wb').write(out)
PY
head -c 2000 "$work/static_textured.glb" > "$broken/truncated.glb"
for f in "$broken"/*.glb; do
  if node "$validator/validate.js" "$f" > "$broken/out.txt" 2>&1; then
    cat "$broken/out.txt"
    echo "check_gltf_validator: the validator accepted a broken file ($(basename "$f"))" >&2
    exit 1
  fi
done
echo "check_gltf_validator: ${#files[@]} files valid, broken files refused"
