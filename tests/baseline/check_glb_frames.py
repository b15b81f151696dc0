#!/usr/bin/python3
"""Checks ins snarf-extract's output: JSON keys, and every frame_NNNNNN.glb a closed mesh
(every edge used by exactly two faces, once in each direction) with per-vertex colours.
Usage: check_glb_frames.py OUT.json DIR FRAMES"""
import json
import math
import os
import struct
import sys

COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
FORMATS = {5121: "B", 5123: "H", 5125: "I", 5126: "f"}


def read_glb(path):
    data = open(path, "rb").read()
    magic, version, length = struct.unpack("<4sII", data[:12])
    assert magic == b"glTF" and version == 2 and length == len(data), path
    jlen, jtype = struct.unpack("<I4s", data[12:20])
    assert jtype == b"JSON"
    gltf = json.loads(data[20:20 + jlen])
    blen, btype = struct.unpack("<I4s", data[20 + jlen:28 + jlen])
    assert btype == b"BIN\x00"
    binary = data[28 + jlen:28 + jlen + blen]

    def accessor(i):
        a = gltf["accessors"][i]
        v = gltf["bufferViews"][a["bufferView"]]
        n, c, fmt = a["count"], COMPONENTS[a["type"]], FORMATS[a["componentType"]]
        off = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        flat = struct.unpack_from("<%d%s" % (n * c, fmt), binary, off)
        return [flat[k * c:(k + 1) * c] for k in range(n)]
    prim = gltf["meshes"][0]["primitives"][0]
    return accessor(prim["attributes"]["POSITION"]), accessor(prim["indices"]), prim["attributes"]


def main():
    info, folder, frames = json.load(open(sys.argv[1])), sys.argv[2], int(sys.argv[3])
    for k in ("frames", "seconds", "seconds_per_frame", "vertices_per_frame", "field_evaluations"):
        assert k in info and math.isfinite(info[k]), (k, info)
    assert info["frames"] == frames and info["vertices_per_frame"] > 50 and info["field_evaluations"] > 0, info
    names = sorted(os.listdir(folder))
    assert names == ["frame_%06d.glb" % f for f in range(frames)], names
    for name in names:
        pos, idx, attrs = read_glb(os.path.join(folder, name))
        assert "COLOR_0" in attrs, name
        flat = [i for t in idx for i in t]
        tris = [flat[k:k + 3] for k in range(0, len(flat), 3)]
        directed = {}
        for a, b, c in tris:
            for e in ((a, b), (b, c), (c, a)):
                directed[e] = directed.get(e, 0) + 1
        bad = [e for e, n in directed.items() if n != 1 or directed.get((e[1], e[0]), 0) != 1]
        assert not bad and len(tris) > 50, "%s: %d of %d edges not closed" % (name, len(bad), len(directed))
        assert all(math.isfinite(x) for p in pos for x in p), name
    print("%s: %d closed frames" % (folder, frames))


main()
