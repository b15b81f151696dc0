#!/usr/bin/env python3
"""Copies an ins dataset with every length multiplied by a factor (metres -> centimetres):
mesh vertices, bone translations and rest joints. Caches are not copied."""
import json, os, shutil, struct, sys

import numpy as np

PLY_TYPES = {"char": "i1", "uchar": "u1", "short": "<i2", "ushort": "<u2", "int": "<i4",
             "uint": "<u4", "float": "<f4", "double": "<f8"}


def scale_ply(src, dst, k):
    data = open(src, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    assert "format binary_little_endian 1.0" in header, src
    fields, count, in_vertex = [], 0, False
    for line in header:
        w = line.split()
        if w[0] == "element":
            in_vertex = w[1] == "vertex"
            if in_vertex:
                count = int(w[2])
        elif w[0] == "property" and in_vertex:
            assert w[1] != "list", src
            fields.append((w[2], PLY_TYPES[w[1]]))
    verts = np.frombuffer(data, dtype=np.dtype(fields), count=count, offset=end).copy()
    for a in "xyz":
        verts[a] *= k
    with open(dst, "wb") as f:
        f.write(data[:end] + verts.tobytes() + data[end + verts.nbytes:])


def scale_bones(src, dst, k):
    data = bytearray(open(src, "rb").read())
    n = struct.unpack("<Q", data[:8])[0]
    meta = json.loads(data[8:8 + n])
    lo, hi = meta["bones"]["data_offsets"]
    b = np.frombuffer(bytes(data[8 + n + lo:8 + n + hi]), dtype="<f4").reshape(meta["bones"]["shape"]).copy()
    b[..., 3] *= k
    data[8 + n + lo:8 + n + hi] = b.tobytes()
    open(dst, "wb").write(data)


def main(src, dst, k):
    k = float(k)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("cache"))
    meta = json.load(open(os.path.join(src, "dataset.json")))
    meta["skeleton"]["rest"] = [[k * x for x in p] for p in meta["skeleton"]["rest"]]
    meta["units"] = "cm" if k == 100 else meta.get("units", "m")
    json.dump(meta, open(os.path.join(dst, "dataset.json"), "w"), indent=2)
    scale_bones(os.path.join(src, "poses.safetensors"), os.path.join(dst, "poses.safetensors"), k)
    for folder in ("frames", "rest"):
        for name in os.listdir(os.path.join(src, folder)):
            if name.endswith(".ply"):
                scale_ply(os.path.join(src, folder, name), os.path.join(dst, folder, name), k)


if __name__ == "__main__":
    main(*sys.argv[1:4])
