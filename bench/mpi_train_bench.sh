#!/bin/bash
# Training throughput on one machine: 1 process x 2 threads against 2 MPI processes x 1
# thread (docs/PERFORMANCE.md, "Training on several processes"), on a toy dataset. Prints
# a Markdown table: the median training points/s over the steps after the first (the CSV
# log's points_per_s: rank 0's step time, the exchange included) and whether both runs
# ended with the same checkpoint bytes.
# usage: bench/mpi_train_bench.sh BUILD/ins [STEPS] [PRESET...]   (default 12 steps, tiny small)
set -euo pipefail
ins=$1
steps=${2:-12}
shift $(($# < 2 ? $# : 2))
presets=("$@")
((${#presets[@]})) || presets=(tiny small)
here=$(cd "$(dirname "$0")" && pwd)
command -v mpirun >/dev/null || { echo "mpi_train_bench: no mpirun (apt-get install openmpi-bin)" >&2; exit 1; }
"$ins" --version | grep -q "MPI: built in" || { echo "mpi_train_bench: $ins is built without MPI" >&2; exit 1; }
[ "$(id -u)" = 0 ] && export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 "$here/../tests/train/make_toy_dataset.py" "$tmp/data" 8 >/dev/null
median_pps() { # the median of points_per_s over steps 2..
  tail -n +3 "$1" | cut -d, -f4 | sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'
}
echo "| preset | layout | training points/s | same checkpoint |"
echo "|---|---|---|---|"
for p in "${presets[@]}"; do
  a=(train --data "$tmp/data" --preset "$p" --steps "$steps" --checkpoint-every "$steps" --frame-points 20000)
  "$ins" "${a[@]}" --out "$tmp/warm-$p.safetensors" --steps 1 >/dev/null # sample caches first
  OMP_NUM_THREADS=2 "$ins" "${a[@]}" --out "$tmp/$p-threads.safetensors" >/dev/null
  OMP_NUM_THREADS=1 mpirun -np 2 --bind-to none -x OMP_NUM_THREADS "$ins" "${a[@]}" --out "$tmp/$p-ranks.safetensors" >/dev/null
  same=no
  cmp -s "$tmp/$p-threads.safetensors" "$tmp/$p-ranks.safetensors" && same=yes
  echo "| $p | 1 process x 2 threads | $(median_pps "$tmp/$p-threads.csv") | |"
  echo "| $p | 2 processes x 1 thread | $(median_pps "$tmp/$p-ranks.csv") | $same |"
done
