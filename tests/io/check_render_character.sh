#!/usr/bin/env bash
# ins render draws a skinned glTF character as a viewer shows it: standing (scene space, +Y
# up), with its JPEG texture. CesiumMan's front view has body at the top (the head) and at
# the bottom (the legs) of the picture; lying down, as in the mesh node's own Z-up space, it
# would fill neither band.
set -eu
ins=$1 png_colours=$2 glb=$3
[ -f "$glb" ] || { echo "check_render_character: skipped: $glb not found (../shared/data)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$ins" render --mesh "$glb" --out "$tmp/r.png" --size 128 --views front
# rows 6..26 right of the view's name, rows 104..124 across
read -r w h head legs <<< "$("$png_colours" "$tmp/r.png" box=50,6,128,26 nonwhite box=0,104,128,124 nonwhite)"
[ "$w" = 128 ] && [ "$h" = 128 ] || { echo "render is ${w}x$h, expected 128x128"; exit 1; }
[ "$head" -gt 40 ] && [ "$legs" -gt 40 ] || { echo "not standing: $head pixels at the top, $legs at the bottom"; exit 1; }
echo "check_render_character: ok ($head pixels at the top, $legs at the bottom)"
