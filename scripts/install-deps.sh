#!/usr/bin/env bash
# Installs everything ins needs to build, test and benchmark, on Debian 12, as root.
# Safe to run again: when every package is already installed it does nothing,
# so it also works on a machine that cannot reach the package registry. Then the
# Khronos glTF validator (npm, pinned by tools/validator/package-lock.json) goes into
# tools/validator/node_modules, skipped when that is already what the lock file says.
set -euo pipefail

packages=(
  build-essential cmake pkg-config     # toolchain; gcc brings libgomp for OpenMP
  check libsubunit-dev                 # unit tests (Check's pkg-config needs subunit)
  libopenblas-dev                      # cblas_sgemm / cblas_dgemm
  libjansson-dev zlib1g-dev libpng-dev # JSON output, PNG plots and textures
  libjpeg-dev                          # JPEG textures of glTF characters
  libcairo2-dev libfontconfig-dev      # figures: anti-aliased lines and text (draw/)
  libcmark-gfm-dev libcmark-gfm-extensions-dev # ins compare's report.html (Markdown tables as HTML)
  fonts-dejavu-core                    # the figures' font, DejaVu Sans
  libtinygltf-dev                      # glTF 2.0 read/write
  libdraco-dev libeigen3-dev           # Draco compression; its headers include Eigen
  libopenexr-dev                       # vertex-animation textures (OpenEXR 3 C API)
  libopenmesh-dev                      # PLY / OBJ
  libopenmpi-dev openmpi-bin           # several processes: mpirun -np N ins train/export (optional)
  python3-numpy python3-torch          # reference dumps for gradient tests
  python3-skimage                      # reference marching cubes for benchmarks
  assimp-testmodels                    # CMU motion-capture BVH clips
  nodejs                               # the Khronos glTF validator (tests)
  clang-14 libclang-rt-14-dev          # libFuzzer harnesses (fuzz/, bench/fuzz.sh)
  libomp-14-dev                        # OpenMP for clang (the fuzz build)
  valgrind                             # scripts/valgrind.py (memcheck over the whole test suite)
  chromium                             # headless browser for the viewer tests (export, compare)
  python3-pil                          # reads its screenshots (tests/export/check_viewer.sh)
  blender                              # imports rig-glb headless (tests/export/check_rig_blender.sh)
)

missing=()
for p in "${packages[@]}"; do
  if [[ "$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null)" != installed ]]; then
    missing+=("$p")
  fi
done
# npm: Debian's package, unless a nodejs build that bundles npm is installed (it would
# conflict with Debian's npm).
if ! command -v npm >/dev/null && [[ "$(dpkg-query -W -f='${db:Status-Status}' npm 2>/dev/null)" != installed ]]; then
  missing+=(npm)
fi
if ((${#missing[@]} > 0)); then
  if ((EUID != 0)); then
    echo "install-deps: missing packages: ${missing[*]}; run this script as root" >&2
    exit 1
  fi
  echo "install-deps: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The glTF validator: npm ci installs exactly the lock file's versions. A copy of the
# lock file in node_modules marks an install that is up to date.
validator="$(cd "$(dirname "$0")/.." && pwd)/tools/validator"
stamp="$validator/node_modules/.ins-package-lock.json"
if ! cmp -s "$validator/package-lock.json" "$stamp"; then
  echo "install-deps: npm ci --prefix tools/validator" >&2
  npm ci --prefix "$validator" --no-audit --no-fund --loglevel=error
  cp "$validator/package-lock.json" "$stamp"
fi

# three.js for `ins export --viewer` (tools/viewer), the same way.
viewer="$(cd "$(dirname "$0")/.." && pwd)/tools/viewer"
stamp="$viewer/node_modules/.ins-package-lock.json"
if ! cmp -s "$viewer/package-lock.json" "$stamp"; then
  echo "install-deps: npm ci --prefix tools/viewer" >&2
  npm ci --prefix "$viewer" --no-audit --no-fund --loglevel=error
  cp "$viewer/package-lock.json" "$stamp"
fi
