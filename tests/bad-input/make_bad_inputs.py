#!/usr/bin/python3
"""Malformed inputs for every reader of outside data, made from valid files at test time.

make_cases(work, base) -> list of cases. `base` holds the valid files (run_bad_inputs.py
makes them with the project's own tools):
  base/data      a toy dataset of 3 frames (tests/train/make_toy_dataset.py)
  base/one       the same with 1 frame (frame-mesh cases fail on the frame that is read first)
  base/model.safetensors   a tiny model on the toy skeleton (make_checkpoint)
  base/three.safetensors   a tiny model on a 3-joint chain
Each case is a dict: name, what (the kind of damage), args (ins arguments, with {out} for
the output path), expect (a regular expression the one-line error must match), out (the
output path: must not appear, or, with "old": true, must keep its bytes)."""
import json
import math
import os
import re
import shutil
import struct
import zlib

BVH_SOURCE = "/usr/share/assimp/models/BVH/01_01.bvh"  # assimp-testmodels (install-deps)


# ---- safetensors ---------------------------------------------------------------------------

def st_read(path):
    raw = open(path, "rb").read()
    n = struct.unpack("<Q", raw[:8])[0]
    return json.loads(raw[8:8 + n]), raw[8 + n:]


def st_bytes(header, data):
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * (-len(h) % 8)
    return struct.pack("<Q", len(h)) + h + data


def st_write(path, header, data):
    open(path, "wb").write(st_bytes(header, data))


def tensor_range(header, name):
    a, b = header[name]["data_offsets"]
    return a, b


def fix_crc(header, data):
    """A checkpoint edited on purpose: its CRC made to match, so only the damage shows."""
    header["__metadata__"]["crc32"] = "%08x" % (zlib.crc32(data) & 0xFFFFFFFF)


def put_f32(data, offset, value):
    return data[:offset] + struct.pack("<f", value) + data[offset + 4:]


# ---- PLY ------------------------------------------------------------------------------------

def ply_read(path):
    raw = open(path, "rb").read()
    end = raw.index(b"end_header\n") + len(b"end_header\n")
    head = raw[:end].decode()
    nv = int(re.search(r"element vertex (\d+)", head).group(1))
    nf = int(re.search(r"element face (\d+)", head).group(1))
    body = raw[end:]
    verts = [struct.unpack_from("<3f", body, 12 * i) for i in range(nv)]
    faces = [struct.unpack_from("<B3i", body, 12 * nv + 13 * i)[1:] for i in range(nf)]
    return verts, faces


def ply_bytes(verts, faces, vcount=None):
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\n"
            "property float y\nproperty float z\nelement face %d\n"
            "property list uchar int vertex_indices\nend_header\n"
            % (len(verts) if vcount is None else vcount, len(faces))).encode()
    return head + b"".join(struct.pack("<3f", *v) for v in verts) + \
        b"".join(struct.pack("<B3i", 3, *f) for f in faces)


# ---- a minimal skinned glTF (the octahedron bound to two joints) ----------------------------

OCTA_V = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
OCTA_F = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]


def png_bytes(w, h, rgb, claim=None):
    """An RGB PNG of w x h pixels; `claim` (W, H): the size its header says instead."""
    raw = b"".join(b"\0" + bytes(rgb) * w for _ in range(h))
    if claim:
        w, h = claim

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def jpeg_bytes(w=8, h=8, claim=None, cut=None):
    """A grey baseline JPEG, built by hand: one quantisation table, DC and AC Huffman tables of
    a single 1-bit code each (DC difference 0, end of block), so every 8x8 block is 2 bits
    of zeros and the image is flat grey. `claim` (W, H): the size its frame header says
    instead; `cut`: drop the entropy-coded data and EOI (a file that ends early)."""
    def seg(marker, body):
        return b"\xff" + bytes([marker]) + struct.pack(">H", len(body) + 2) + body
    blocks = ((w + 7) // 8) * ((h + 7) // 8)
    bits = "00" * blocks
    bits += "1" * (-len(bits) % 8)
    data = bytes(int(bits[i:i + 8], 2) for i in range(0, len(bits), 8)).replace(b"\xff", b"\xff\x00")
    fw, fh = claim or (w, h)
    one_code = bytes([1] + [0] * 15) + b"\x00"  # one code of length 1, for symbol 0
    head = (b"\xff\xd8" + seg(0xDB, b"\x00" + bytes([1] * 64)) +
            seg(0xC0, struct.pack(">BHHB", 8, fh, fw, 1) + b"\x01\x11\x00") +
            seg(0xC4, b"\x00" + one_code) + seg(0xC4, b"\x10" + one_code) +
            seg(0xDA, b"\x01\x01\x00\x00\x3f\x00"))
    return head if cut else head + data + b"\xff\xd9"


def skinned_gltf(positions=OCTA_V, joint_of=None, texture=None):
    """(json dict, bin bytes) of a skinned character that ins synth --character reads."""
    scale = 0.3
    pos = [(scale * x, scale * y + 0.5, scale * z) for x, y, z in positions]
    joints = joint_of or [1 if p[1] > 0.5 else 0 for p in pos]
    views, accessors, bin_ = [], [], b""

    def add(data, **acc):
        nonlocal bin_
        bin_ += b"\0" * (-len(bin_) % 4)
        views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(data)})
        bin_ += data
        acc["bufferView"] = len(views) - 1
        accessors.append(acc)
        return len(accessors) - 1
    finite = [p for p in pos if all(math.isfinite(c) for c in p)] or [(0, 0, 0)]
    a_pos = add(b"".join(struct.pack("<3f", *p) for p in pos), componentType=5126, count=len(pos),
                type="VEC3", min=[min(p[i] for p in finite) for i in range(3)],
                max=[max(p[i] for p in finite) for i in range(3)])
    a_idx = add(b"".join(struct.pack("<3H", *f) for f in OCTA_F), componentType=5123,
                count=3 * len(OCTA_F), type="SCALAR")
    a_uv = add(b"".join(struct.pack("<2f", 0.5 + 0.5 * x, 0.5 - 0.5 * y) for x, y, _ in positions),
               componentType=5126, count=len(pos), type="VEC2")
    a_j = add(b"".join(struct.pack("<4B", j, 0, 0, 0) for j in joints), componentType=5121,
              count=len(pos), type="VEC4")
    a_w = add(b"".join(struct.pack("<4f", 1, 0, 0, 0) for _ in pos), componentType=5126,
              count=len(pos), type="VEC4")
    ibm = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.3, 0, 1, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.7, 0, 1]
    a_ibm = add(struct.pack("<32f", *ibm), componentType=5126, count=2, type="MAT4")
    a_t = add(struct.pack("<2f", 0, 1), componentType=5126, count=2, type="SCALAR", min=[0], max=[1])
    a_r = add(struct.pack("<8f", 0, 0, 0, 1, 0, 0, 0.38268343, 0.92387953), componentType=5126,
              count=2, type="VEC4")
    prim = {"attributes": {"POSITION": a_pos, "TEXCOORD_0": a_uv, "JOINTS_0": a_j, "WEIGHTS_0": a_w},
            "indices": a_idx}
    doc = {"asset": {"version": "2.0", "generator": "ins tests/bad-input"}, "scene": 0,
           "scenes": [{"nodes": [0, 1]}],
           "nodes": [{"name": "body", "mesh": 0, "skin": 0},
                     {"name": "root", "translation": [0, 0.3, 0], "children": [2]},
                     {"name": "top", "translation": [0, 0.4, 0]}],
           "meshes": [{"primitives": [prim]}],
           "skins": [{"joints": [1, 2], "inverseBindMatrices": a_ibm}],
           "animations": [{"name": "bend", "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}],
                           "samplers": [{"input": a_t, "output": a_r, "interpolation": "LINEAR"}]}]}
    if texture is not None:
        bin_ += b"\0" * (-len(bin_) % 4)
        views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(texture)})
        bin_ += texture
        mime = "image/jpeg" if texture[:2] == b"\xff\xd8" else "image/png"
        doc["images"] = [{"bufferView": len(views) - 1, "mimeType": mime}]
        doc["textures"] = [{"source": 0}]
        doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        prim["material"] = 0
    doc["bufferViews"] = views
    doc["accessors"] = accessors
    doc["buffers"] = [{"byteLength": len(bin_)}]
    return doc, bin_


def glb_bytes(doc, bin_, json_length=None):
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    bin_ += b"\0" * (-len(bin_) % 4)
    total = 12 + 8 + len(js) + 8 + len(bin_)
    return (struct.pack("<4sII", b"glTF", 2, total) +
            struct.pack("<I4s", len(js) if json_length is None else json_length, b"JSON") + js +
            struct.pack("<I4s", len(bin_), b"BIN\0") + bin_)


# ---- BVH ------------------------------------------------------------------------------------

def bvh_short(frames=3):
    """01_01.bvh (the CMU skeleton the procedural character has) cut to `frames` frames."""
    lines = open(BVH_SOURCE).read().splitlines()
    m = lines.index("MOTION")
    return lines[:m + 1], lines[m + 3:m + 3 + frames]


def bvh_text(head, frames, count=None, frame_time="0.0083333"):
    return "\n".join(head + ["Frames: %s" % (len(frames) if count is None else count),
                             "Frame Time: %s" % frame_time] + frames) + "\n"


# ---- the cases ------------------------------------------------------------------------------

def make_cases(work, base):
    cases = []
    data, one = os.path.join(base, "data"), os.path.join(base, "one")
    model = os.path.join(base, "model.safetensors")

    def case_dir(name, src=None):
        d = os.path.join(work, name)
        if src:
            shutil.copytree(src, d)
        else:
            os.makedirs(d)
        return d

    # -- datasets: ins train --resume on a good checkpoint, which must keep its bytes
    def dataset_case(name, what, expect, edit, src=data, fresh=False):
        d = case_dir(name, src)
        edit(d)
        out = os.path.join(d, "model.safetensors")
        if fresh:  # a new model (the skin-weight fit runs only then): OUT must not appear
            cases.append({"name": name, "what": what, "expect": expect, "out": out,
                          "args": ["train", "--data", d, "--steps", "1", "--preset", "tiny",
                                   "--init-lbs-from-skin", "--out", out]})
            return
        shutil.copy(model, out)
        cases.append({"name": name, "what": what, "expect": expect, "out": out, "old": True,
                      "args": ["train", "--data", d, "--steps", "1", "--resume", "--out", out]})

    def edit_json(fn):
        def edit(d):
            p = os.path.join(d, "dataset.json")
            doc = json.load(open(p))
            fn(doc)
            json.dump(doc, open(p, "w"))
        return edit

    def write_text(rel, text):
        def edit(d):
            open(os.path.join(d, rel), "w").write(text)
        return edit

    def truncate(rel, keep):
        def edit(d):
            p = os.path.join(d, rel)
            raw = open(p, "rb").read()
            open(p, "wb").write(raw[:int(len(raw) * keep) if keep < 1 else keep])
        return edit

    dataset_case("json_missing", "missing file", r"not a dataset|dataset\.json",
                 lambda d: os.remove(os.path.join(d, "dataset.json")))
    dataset_case("json_truncated", "truncated", r"dataset\.json:\d+", truncate("dataset.json", 0.5))
    dataset_case("json_wrong_format", "wrong magic", r"format is not 'ins-dataset-1'",
                 edit_json(lambda j: j.update(format="ins-dataset-0")))
    dataset_case("json_zero_frames", "zero frames", r"'frames' must be a positive integer",
                 edit_json(lambda j: j.update(frames=0)))
    dataset_case("json_absurd_frames", "absurd count", r"'frames' must be a positive integer",
                 edit_json(lambda j: j.update(frames=10 ** 12)))
    dataset_case("json_skeleton_cycle", "cycle in a skeleton", r"parent",
                 edit_json(lambda j: j["skeleton"].update(parents=[1, 0])))
    dataset_case("json_self_parent", "cycle in a skeleton", r"parent",
                 edit_json(lambda j: j["skeleton"].update(parents=[-1, 1])))
    dataset_case("json_joint_counts", "mismatched joint counts", r"2 joints but 3 parents",
                 edit_json(lambda j: j["skeleton"].update(parents=[-1, 0, 1])))
    dataset_case("json_too_many_joints", "absurd count", r"joints \(1 to 256",
                 edit_json(lambda j: j["skeleton"].update(joints=["j%d" % i for i in range(257)],
                                                          parents=[-1] + list(range(256)),
                                                          rest=[[0, 0, 0]] * 257)))
    dataset_case("json_rest_inf", "NaN and Inf values", r"dataset\.json:\d+|not finite",
                 lambda d: open(os.path.join(d, "dataset.json"), "w").write(
                     open(os.path.join(data, "dataset.json")).read().replace("-0.2", "1e999", 1)))
    dataset_case("json_rest_nan", "NaN and Inf values", r"dataset\.json:\d+|not finite",
                 lambda d: open(os.path.join(d, "dataset.json"), "w").write(
                     open(os.path.join(data, "dataset.json")).read().replace("-0.2", "NaN", 1)))

    poses = "poses.safetensors"
    dataset_case("poses_truncated", "truncated", r"poses\.safetensors.*(truncated|offsets)", truncate(poses, 0.8))
    dataset_case("poses_empty", "truncated", r"poses\.safetensors.*too short", truncate(poses, 0))
    dataset_case("poses_wrong_magic", "wrong magic", r"poses\.safetensors.*(header length|not a safetensors)",
                 lambda d: open(os.path.join(d, poses), "wb").write(b"PK\x03\x04" + b"\xff" * 60))
    dataset_case("poses_bad_json", "corrupt header", r"poses\.safetensors.*not valid JSON",
                 lambda d: open(os.path.join(d, poses), "wb").write(struct.pack("<Q", 8) + b"{\"bones\"" + b"\0" * 16))

    def edit_poses(fn):
        def edit(d):
            p = os.path.join(d, poses)
            h, b = st_read(p)
            h, b = fn(h, b)
            st_write(p, h, b)
        return edit

    def poses_value(v):
        return edit_poses(lambda h, b: (h, put_f32(b, tensor_range(h, "bones")[0] + 4 * 13, v)))
    dataset_case("poses_nan", "NaN and Inf values", r"frame 0, bone 1 is not finite", poses_value(float("nan")))
    dataset_case("poses_inf", "NaN and Inf values", r"frame 0, bone 1 is not finite", poses_value(float("inf")))

    def more_frames(h, b):
        h["bones"]["shape"][0] = 2
        h["bones"]["data_offsets"][1] = h["bones"]["data_offsets"][0] + 2 * 2 * 12 * 4
        return h, b[:2 * 2 * 12 * 4]
    dataset_case("poses_frame_count", "mismatched counts", r"'bones' is for 2 frames of 2 joints, the dataset has 3",
                 edit_poses(more_frames))

    def offsets_out(h, b):
        h["bones"]["data_offsets"][1] += 4 * 10 ** 9
        return h, b
    dataset_case("poses_offsets", "indices out of range", r"bad data offsets", edit_poses(offsets_out))

    def absurd_shape(h, b):
        h["bones"]["shape"] = [2 ** 62, 2, 3, 4]
        return h, b
    dataset_case("poses_absurd_shape", "absurd count", r"bad shape", edit_poses(absurd_shape))

    def f64(h, b):
        h["bones"]["dtype"] = "F64"
        a, e = h["bones"]["data_offsets"]
        h["bones"]["data_offsets"][1] = a + 2 * (e - a)
        return h, b + b
    dataset_case("poses_f64", "wrong type", r"must be F32", edit_poses(f64))
    dataset_case("poses_missing", "missing file", r"poses\.safetensors", lambda d: os.remove(os.path.join(d, poses)))

    # -- frame meshes (1-frame dataset, so the bad frame is the one read)
    frame = "frames/000000.ply"
    verts, faces = ply_read(os.path.join(one, frame))

    def frame_bytes(raw):
        return lambda d: open(os.path.join(d, frame), "wb").write(raw)
    dataset_case("frame_missing", "missing file", r"000000\.ply", lambda d: os.remove(os.path.join(d, frame)), one)
    dataset_case("frame_truncated", "truncated", r"000000\.ply: binary PLY body is truncated", truncate(frame, 0.6), one)
    dataset_case("frame_wrong_magic", "wrong magic", r"000000\.ply: not a PLY file", frame_bytes(b"plx\n" + b"\0" * 64), one)
    dataset_case("frame_absurd_count", "absurd count", r"000000\.ply: PLY header announces", frame_bytes(ply_bytes(verts, faces, 2 ** 31 - 1)), one)
    dataset_case("frame_index_range", "indices out of range", r"000000\.ply",
                 frame_bytes(ply_bytes(verts, [(0, 1, len(verts) + 5)] + faces[1:])), one)
    # a few missing faces are accepted (labels by winding number, a warning); half the
    # mesh missing is past the bound (sample/README.md, "Open meshes")
    dataset_case("frame_large_holes", "mesh with large holes", r"000000\.ply.*holes too large.*boundary",
                 frame_bytes(ply_bytes(verts, faces[:len(faces) // 2])), one)
    dataset_case("frame_empty", "empty mesh", r"000000\.ply.*(no triangles|empty)", frame_bytes(ply_bytes([], [])), one)
    dataset_case("frame_nan_vertex", "NaN and Inf values", r"000000\.ply.*(finite|NaN)",
                 frame_bytes(ply_bytes([(float("nan"), 0, 0)] + verts[1:], faces)), one)

    # -- rest skin (read by --init-lbs-from-skin)
    skin = "rest/skin.safetensors"

    def edit_skin(fn):
        def edit(d):
            p = os.path.join(d, skin)
            h, b = st_read(p)
            h, b = fn(h, b)
            st_write(p, h, b)
        return edit

    def skin_rows(h, b):
        n = h["weights"]["shape"][0] - 1
        h["weights"]["shape"][0] = n
        h["weights"]["data_offsets"][1] = h["weights"]["data_offsets"][0] + n * 2 * 4
        return h, b[:n * 8]
    dataset_case("skin_vertex_count", "mismatched counts", r"skin\.safetensors: 'weights' is \[\d+, 2\], the rest mesh has",
                 edit_skin(skin_rows), fresh=True)
    dataset_case("skin_nan", "NaN and Inf values", r"skin weight .* not a finite",
                 edit_skin(lambda h, b: (h, put_f32(b, 4 * 7, float("nan")))), fresh=True)

    # -- checkpoints: ins eval and ins extract; an existing output must keep its bytes
    def model_case(name, what, expect, edit, command="eval"):
        d = case_dir(name)
        m = os.path.join(d, "model.safetensors")
        shutil.copy(model, m)
        edit(m)
        if command == "eval":
            cases.append({"name": name, "what": what, "expect": expect, "out": None,
                          "args": ["eval", "--model", m, "--data", data, "--points", "2000", "--json"]})
        else:
            out = os.path.join(d, "old.ply")
            open(out, "w").write("an older mesh\n")
            cases.append({"name": name, "what": what, "expect": expect, "out": out, "old": True,
                          "args": ["extract", "--model", m, "--res", "16", "--out", out]})

    def edit_model(fn, crc=True):
        def edit(m):
            h, b = st_read(m)
            h, b = fn(h, b)
            if crc:
                fix_crc(h, b)
            st_write(m, h, b)
        return edit

    model_case("model_truncated", "truncated", r"model\.safetensors.*(truncated|offsets)",
               lambda m: open(m, "r+b").truncate(os.path.getsize(m) * 7 // 10))
    model_case("model_wrong_magic", "wrong magic", r"not a safetensors file",
               lambda m: open(m, "wb").write(b"\x89HDF\r\n\x1a\n" + b"\0" * 100), "extract")
    model_case("model_header_length", "absurd count", r"bad header length",
               lambda m: open(m, "r+b").write(struct.pack("<Q", 2 ** 63)))
    model_case("model_checksum", "corrupt data", r"checksum mismatch",
               edit_model(lambda h, b: (h, b[:100] + bytes([b[100] ^ 0x55]) + b[101:]), crc=False), "extract")
    model_case("model_not_checkpoint", "wrong kind", r"not an ins checkpoint",
               edit_model(lambda h, b: (dict(h, __metadata__={"format": "other"}), b), crc=False))

    def drop_tensor(h, b):
        del h["skeleton.parents"]
        return h, b
    model_case("model_missing_tensor", "missing part", r"tensor 'skeleton\.parents' is missing", edit_model(drop_tensor))

    def first_real(h):
        return min((v["data_offsets"][0], k) for k, v in h.items()
                   if k != "__metadata__" and v["dtype"] == "F32" and not k.startswith("skeleton"))[1]
    model_case("model_nan_weight", "NaN and Inf values", r"not finite",
               edit_model(lambda h, b: (h, put_f32(b, tensor_range(h, first_real(h))[0], float("nan")))))
    model_case("model_inf_weight", "NaN and Inf values", r"not finite",
               edit_model(lambda h, b: (h, put_f32(b, tensor_range(h, first_real(h))[0] + 8, float("inf")))), "extract")
    model_case("model_nan_joint", "NaN and Inf values", r"not finite",
               edit_model(lambda h, b: (h, put_f32(b, tensor_range(h, "skeleton.rest_joints")[0] + 4, float("nan")))))

    def parents(values):
        def fn(h, b):
            a = tensor_range(h, "skeleton.parents")[0]
            return h, b[:a] + struct.pack("<%di" % len(values), *values) + b[a + 4 * len(values):]
        return fn
    model_case("model_skeleton_cycle", "cycle in a skeleton", r"skeleton is broken: .*cycle", edit_model(parents([1, 0])))
    model_case("model_parent_range", "indices out of range", r"skeleton is broken: .*outside",
               edit_model(parents([-1, 7])), "extract")

    def bad_config(h, b):
        cfg = json.loads(h["__metadata__"]["config"])
        cfg["occ_hidden"] = 10 ** 7
        h["__metadata__"]["config"] = json.dumps(cfg)
        return h, b
    model_case("model_absurd_config", "absurd count", r"config", edit_model(bad_config))
    d = case_dir("model_joint_count")
    cases.append({"name": "model_joint_count", "what": "mismatched joint counts",
                  "expect": r"3 (bones|joints).*2|2 (bones|joints).*3", "out": None,
                  "args": ["eval", "--model", os.path.join(base, "three.safetensors"), "--data", data, "--json"]})

    # -- BVH motions: ins synth --motion X.bvh (procedural character, coarse)
    def bvh_case(name, what, expect, text):
        d = case_dir(name)
        p = os.path.join(d, "clip.bvh")
        open(p, "w" if isinstance(text, str) else "wb").write(text)
        cases.append({"name": name, "what": what, "expect": expect, "out": os.path.join(d, "out"),
                      "args": ["synth", "--character", "procedural", "--cells", "32", "--motion", p,
                               "--frames", "2", "--out", os.path.join(d, "out")]})
    if os.path.exists(BVH_SOURCE):
        head, frames = bvh_short()
        good = bvh_text(head, frames)
        bvh_case("bvh_truncated", "truncated", r"clip\.bvh:\d+: .*(ends|truncated|end of file)", good[:len(good) // 3])
        bvh_case("bvh_wrong_magic", "wrong magic", r"clip\.bvh:1: expected 'HIERARCHY'", "HIERARCHX\n" + good[10:])
        bvh_case("bvh_zero_frames", "zero frames", r"clip\.bvh.*(no frames|0 frames|zero)", bvh_text(head, []))
        bvh_case("bvh_absurd_frames", "absurd count", r"clip\.bvh:\d+: Frames: 1e\+12", bvh_text(head, frames, "1000000000000"))
        bvh_case("bvh_nan", "NaN and Inf values", r"not a finite number", bvh_text(head, [frames[0], frames[1].replace(" ", " nan ", 1), frames[2]]))
        bvh_case("bvh_inf", "NaN and Inf values", r"not a finite number", bvh_text(head, [frames[0].replace(" ", " -inf ", 1)] + frames[1:]))
        bvh_case("bvh_frame_count", "mismatched counts", r"truncated MOTION: 'Frames: 5'", bvh_text(head, frames, 5))
        bvh_case("bvh_short_line", "truncated", r"frame 1 has \d+ values", bvh_text(head, [frames[0], frames[1].rsplit(" ", 3)[0], frames[2]]))
        bvh_case("bvh_binary", "wrong magic", r"binary data", good[:200] + "\0" + good[200:])
        renamed = good.replace("LeftUpLeg", "LeftThigh")
        bvh_case("bvh_joint_names", "mismatched joints", r"LeftUpLeg|joint", renamed)
        bvh_case("bvh_frame_time", "zero frame time", r"Frame Time 0 is not positive", bvh_text(head, frames, frame_time="0"))

    # -- glTF characters: ins synth --character X.glb (and their PNG textures)
    def glb_case(name, what, expect, raw):
        d = case_dir(name)
        p = os.path.join(d, "character.glb")
        open(p, "wb").write(raw)
        cases.append({"name": name, "what": what, "expect": expect, "out": os.path.join(d, "out"),
                      "args": ["synth", "--character", p, "--motion", "random", "--frames", "2",
                               "--out", os.path.join(d, "out")]})
    doc, bin_ = skinned_gltf(texture=png_bytes(4, 4, (200, 40, 40)))
    good = glb_bytes(doc, bin_)
    glb_case("glb_truncated", "truncated", r"character\.glb", good[:len(good) * 2 // 3])
    glb_case("glb_wrong_magic", "wrong magic", r"character\.glb", b"glTX" + good[4:])
    glb_case("glb_json_length", "absurd count", r"character\.glb", glb_bytes(doc, bin_, json_length=2 ** 31))
    d2 = json.loads(json.dumps(doc))
    d2["accessors"][0]["count"] = 10 ** 9
    glb_case("glb_accessor_count", "indices out of range", r"character\.glb.*(accessor|buffer|bounds|out of)", glb_bytes(d2, bin_))
    doc3, bin3 = skinned_gltf(joint_of=[0, 0, 5, 0, 0, 0])
    glb_case("glb_joint_index", "indices out of range", r"character\.glb.*joint", glb_bytes(doc3, bin3))
    doc4, bin4 = skinned_gltf(positions=[(float("nan"), 0, 0)] + OCTA_V[1:])
    glb_case("glb_nan_position", "NaN and Inf values", r"character\.glb.*(finite|NaN)", glb_bytes(doc4, bin4))
    d5 = json.loads(json.dumps(doc))
    del d5["nodes"][0]["skin"]
    glb_case("glb_no_skin", "missing part", r"character\.glb.*skin", glb_bytes(d5, bin_))
    d6 = json.loads(json.dumps(doc))
    d6["meshes"][0]["primitives"][0]["indices"] = 99
    glb_case("glb_bad_index_accessor", "indices out of range", r"character\.glb", glb_bytes(d6, bin_))
    bad_png = png_bytes(4, 4, (1, 2, 3))
    bad_png = bad_png[:40] + b"\xde\xad\xbe\xef" * 4 + bad_png[56:]
    doc7, bin7 = skinned_gltf(texture=bad_png)
    glb_case("glb_corrupt_png", "corrupt texture", r"character\.glb.*(image|PNG|texture)", glb_bytes(doc7, bin7))
    huge = png_bytes(1, 1, (1, 2, 3), claim=(1000000, 1000000))
    doc8, bin8 = skinned_gltf(texture=huge)
    glb_case("glb_huge_png", "absurd count", r"character\.glb.*(image|PNG|texture)", glb_bytes(doc8, bin8))
    doc10, bin10 = skinned_gltf(texture=jpeg_bytes(cut=True))
    glb_case("glb_truncated_jpeg", "corrupt texture", r"character\.glb.*JPEG.*(end|cannot decode)", glb_bytes(doc10, bin10))
    doc11, bin11 = skinned_gltf(texture=jpeg_bytes(claim=(65000, 65000)))
    glb_case("glb_huge_jpeg", "absurd count", r"character\.glb.*JPEG: size 65000 x 65000 is out of range", glb_bytes(doc11, bin11))
    d9 = json.loads(json.dumps(doc))
    d9["nodes"][2]["children"] = [1]  # root -> top -> root
    glb_case("glb_node_cycle", "cycle in a skeleton", r"character\.glb.*(cycle|parent|node)", glb_bytes(d9, bin_))

    # -- controls: the valid files these were made from are accepted (else the cases prove nothing)
    d = case_dir("control_glb")
    open(os.path.join(d, "character.glb"), "wb").write(good)
    doc_j, bin_j = skinned_gltf(texture=jpeg_bytes(16, 8))
    open(os.path.join(d, "jpeg_character.glb"), "wb").write(glb_bytes(doc_j, bin_j))
    controls = [["synth", "--character", os.path.join(d, "character.glb"), "--motion", "random", "--frames", "2",
                 "--out", os.path.join(d, "out")],
                ["synth", "--character", os.path.join(d, "jpeg_character.glb"), "--motion", "random",
                 "--frames", "2", "--out", os.path.join(d, "jpeg_out")],
                ["extract", "--model", model, "--res", "16", "--out", os.path.join(d, "mesh.ply")],
                ["train", "--data", one, "--steps", "1", "--out", os.path.join(d, "model.safetensors"),
                 "--init-lbs-from-skin", "--preset", "tiny"]]
    if os.path.exists(BVH_SOURCE):
        open(os.path.join(d, "clip.bvh"), "w").write(bvh_text(*bvh_short()))
        controls.append(["synth", "--character", "procedural", "--cells", "32", "--motion",
                         os.path.join(d, "clip.bvh"), "--frames", "2", "--out", os.path.join(d, "bvh_out")])
    return cases, controls
