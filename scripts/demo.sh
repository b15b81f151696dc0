#!/usr/bin/env bash
# The main job on the built-in character, end to end with what exists today: synthesise
# a training set (walk) and an unseen motion (kick), train an INS model, evaluate it on
# both. Usage: scripts/demo.sh [OUT_DIR] [PRESET] [STEPS]   (default: demo-out tiny 300)
# Run from the repository root after building into build/ (README's first command).
set -euo pipefail
out=${1:-demo-out}
preset=${2:-tiny}
steps=${3:-300}
ins=${INS:-./build/ins}
[ -x "$ins" ] || { echo "demo: $ins not found: build first (README)" >&2; exit 2; }
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "demo: $out exists and is not empty: choose another directory" >&2
  exit 2
fi
mkdir -p "$out"
"$ins" synth --character procedural --motion walk --frames 8 --deform dqs --out "$out/train-walk"
"$ins" synth --character procedural --motion kick --frames 4 --deform dqs --out "$out/test-kick"
"$ins" train --data "$out/train-walk" --preset "$preset" --steps "$steps" --init-lbs-from-skin \
  --out "$out/model.safetensors" --json > "$out/train.json"
"$ins" eval --model "$out/model.safetensors" --data "$out/train-walk" --points 50000 --json > "$out/eval-train.json"
"$ins" eval --model "$out/model.safetensors" --data "$out/test-kick" --points 50000 --json > "$out/eval-test.json"
echo "datasets:   $out/train-walk, $out/test-kick"
echo "model:      $out/model.safetensors (loss log model.csv, curve model.png)"
echo "training:   $(cat "$out/train.json")"
echo "seen walk:  $(cat "$out/eval-train.json")"
echo "unseen kick: $(cat "$out/eval-test.json")"
