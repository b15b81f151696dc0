#!/usr/bin/env python3
"""Times scikit-image's marching cubes on a raw volume, for bench/mc_bench.c.

usage: mc_skimage.py RAW NX NY NZ ISO [REPEATS]

RAW holds NZ*NY*NX little-endian float32 samples, x fastest ([nz][ny][nx], as
ins_mc_mesh_grid takes them). Prints one line: "skimage SECONDS VERTICES TRIANGLES", the
best of REPEATS (default 3) calls of skimage.measure.marching_cubes (Lewiner's method, its
default), timed around the call only (the file is read before).
"""
import sys
import time

import numpy as np
from skimage import measure


def main(argv):
    if len(argv) not in (6, 7):
        sys.stderr.write(__doc__)
        return 2
    path = argv[1]
    nx, ny, nz = (int(a) for a in argv[2:5])
    iso = float(argv[5])
    repeats = int(argv[6]) if len(argv) == 7 else 3
    volume = np.fromfile(path, dtype="<f4")
    if volume.size != nx * ny * nz:
        sys.stderr.write(f"mc_skimage: {path} has {volume.size} samples, not {nx}*{ny}*{nz}\n")
        return 1
    volume = volume.reshape(nz, ny, nx)
    best = float("inf")
    verts = faces = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        verts, faces, _normals, _values = measure.marching_cubes(volume, level=iso)
        best = min(best, time.perf_counter() - t0)
    print(f"skimage {best:.6f} {len(verts)} {len(faces)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
