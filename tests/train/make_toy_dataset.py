#!/usr/bin/python3
"""A small dataset in the documented format (docs/DATASET.md) for the CLI tests: an
ellipsoid made by subdividing an icosahedron, carried by a two-bone skeleton whose root
turns a little each frame. Usage: make_toy_dataset.py DIR FRAMES [helper]
With `helper` the skeleton has a third joint, a leaf above the body that no vertex is
skinned to (a helper or end site: skin weight 0 everywhere)."""
import json
import math
import os
import struct
import sys


def icosphere(levels):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = [tuple(c / math.sqrt(sum(x * x for x in p)) for c in p) for p in v]
    for _ in range(levels):
        mid, nf = {}, []

        def m(a, b):
            k = (min(a, b), max(a, b))
            if k not in mid:
                p = [(v[a][i] + v[b][i]) / 2 for i in range(3)]
                n = math.sqrt(sum(x * x for x in p))
                v.append(tuple(x / n for x in p))
                mid[k] = len(v) - 1
            return mid[k]
        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return v, f


def write_ply(path, verts, faces):
    with open(path, "wb") as out:
        out.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\n"
                   "property float x\nproperty float y\nproperty float z\nelement face %d\n"
                   "property list uchar int vertex_indices\nend_header\n" % (len(verts), len(faces))).encode())
        for p in verts:
            out.write(struct.pack("<3f", *p))
        for a, b, c in faces:
            out.write(struct.pack("<B3i", 3, a, b, c))


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0]]


def main(argv):
    out, frames = argv[1], int(argv[2])
    helper = len(argv) > 3 and argv[3] == "helper"
    J = 3 if helper else 2
    os.makedirs(os.path.join(out, "frames"), exist_ok=True)
    v, f = icosphere(3)
    rest = [(0.35 * x, 0.5 * y, 0.25 * z) for x, y, z in v]
    bones = []
    for t in range(frames):
        B = rot_y(0.15 * t)
        bones.append([B] * J)  # every bone moves the body rigidly
        posed = [tuple(sum(B[i][j] * p[j] for j in range(3)) + B[i][3] for i in range(3)) for p in rest]
        write_ply(os.path.join(out, "frames", "%06d.ply" % t), posed, f)
    meta = {"format": "ins-dataset-1", "units": "m", "frames": frames, "fps": 30,
            "skeleton": {"joints": ["root", "top", "helper"][:J], "parents": [-1, 0, 1][:J],
                         "rest": [[0, -0.2, 0], [0, 0.2, 0], [0, 0.9, 0]][:J]},
            "correspondence": True, "source": {"character": "toy ellipsoid"}}
    with open(os.path.join(out, "dataset.json"), "w") as fh:
        json.dump(meta, fh, indent=1)
    data = b"".join(struct.pack("<f", x) for fr in bones for b in fr for row in b for x in row)
    header = json.dumps({"bones": {"dtype": "F32", "shape": [frames, J, 3, 4],
                                   "data_offsets": [0, len(data)]}}).encode()
    header += b" " * (-len(header) % 8)
    with open(os.path.join(out, "poses.safetensors"), "wb") as fh:
        fh.write(struct.pack("<Q", len(header)) + header + data)
    # the rest pose and its skin weights: the lower half follows the root, the upper the top
    os.makedirs(os.path.join(out, "rest"), exist_ok=True)
    write_ply(os.path.join(out, "rest", "mesh.ply"), rest, f)
    w = []
    for _, y, _ in rest:
        top = min(1.0, max(0.0, (y + 0.25) / 0.5))
        w += [1 - top, top] + [0] * (J - 2)
    data = b"".join(struct.pack("<f", x) for x in w)
    header = json.dumps({"weights": {"dtype": "F32", "shape": [len(rest), J],
                                     "data_offsets": [0, len(data)]}}).encode()
    header += b" " * (-len(header) % 8)
    with open(os.path.join(out, "rest", "skin.safetensors"), "wb") as fh:
        fh.write(struct.pack("<Q", len(header)) + header + data)


if __name__ == "__main__":
    main(sys.argv)
