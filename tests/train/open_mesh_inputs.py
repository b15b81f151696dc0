#!/usr/bin/python3
"""Open meshes for the command-line tests (check_open_meshes.sh), made from valid files:
  open_mesh_inputs.py ply FILE.ply N       drops the last N faces of a binary PLY (in place)
  open_mesh_inputs.py glb IN.glb OUT.glb T   makes triangles of the first mesh primitive
      degenerate (every index the triangle's first), which the welded mesh drops: T "few"
      makes 6 triangles far apart (6 holes of 3 edges: 18 boundary edges), T "half" the
      first half of them."""
import json
import struct
import sys


def drop_faces(path, n):
    raw = open(path, "rb").read()
    end = raw.index(b"end_header\n") + len(b"end_header\n")
    header = raw[:end].decode()
    nv = int(header.split("element vertex ")[1].split()[0])
    nf = int(header.split("element face ")[1].split()[0])
    assert "property list uchar int vertex_indices" in header and nf > n
    header = header.replace("element face %d" % nf, "element face %d" % (nf - n))
    body = raw[end:end + 12 * nv + 13 * (nf - n)]  # float xyz; uchar count + 3 int32
    open(path, "wb").write(header.encode() + body)


def degenerate_triangles(src, dst, which):
    raw = bytearray(open(src, "rb").read())
    json_len = struct.unpack("<I", raw[12:16])[0]
    doc = json.loads(bytes(raw[20:20 + json_len]))
    bin_start = 20 + json_len + 8  # the BIN chunk's data, after its length and type
    acc = doc["accessors"][doc["meshes"][0]["primitives"][0]["indices"]]
    view = doc["bufferViews"][acc["bufferView"]]
    size, fmt = {5121: (1, "<B"), 5123: (2, "<H"), 5125: (4, "<I")}[acc["componentType"]]
    base = bin_start + view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    tris = acc["count"] // 3
    picks = [tris * (2 * k + 1) // 12 for k in range(6)] if which == "few" else range(tris // 2)
    for t in picks:
        first = struct.unpack_from(fmt, raw, base + 3 * t * size)[0]
        for k in (1, 2):
            struct.pack_into(fmt, raw, base + (3 * t + k) * size, first)
    open(dst, "wb").write(raw)


if __name__ == "__main__":
    if sys.argv[1] == "ply":
        drop_faces(sys.argv[2], int(sys.argv[3]))
    else:
        degenerate_triangles(sys.argv[2], sys.argv[3], sys.argv[4])
