#!/usr/bin/env python3
"""Turns an `ins synth` dataset back into what a user brings to `ins dataset`: one mesh
file per frame (OBJ or ASCII PLY) and the motion as POSES.json (docs/DATASET.md), with
per-joint local rotations as quaternions (x, y, z, w). The synthetic skeletons have
identity rest rotations, so a joint's local rotation is its parent's bone rotation,
transposed, times its own.

usage: export_dataset.py DATASET OUT_DIR [--scale S] [--z-up] [--ply|--glb [--glb-nodes]] [--names] [--bvh]
  --scale S  multiply every length by S (meshes and motion; 100 writes centimetres)
  --z-up     turn +Y up into +Z up (x, y, z) -> (x, -z, y)
  --ply      ASCII PLY meshes instead of OBJ
  --glb      binary glTF meshes (one mesh, positions and indices) instead of OBJ
  --glb-nodes  the glTF mesh on a child node turned back to +Y up (-90 degrees about X, if
             --z-up) under a root node scaled by 1 / S, as Blender writes a Z-up scene in
             centimetres: in scene space the meshes are in metres and +Y up again
  --names    frame names in POSES.json and scan_NNN file names
  --bvh      the motion as motion.bvh too (rotations Z X Y, the root with positions)
"""
import json
import math
import os
import struct
import sys


def read_ply(path):
    with open(path, 'rb') as f:
        data = f.read()
    end = data.index(b'end_header\n') + len(b'end_header\n')
    header = data[:end].decode().split('\n')
    nv = nf = 0
    for line in header:
        if line.startswith('element vertex'):
            nv = int(line.split()[2])
        if line.startswith('element face'):
            nf = int(line.split()[2])
    assert 'property float x' in header and 'property list uchar int vertex_indices' in header
    verts = list(struct.iter_unpack('<3f', data[end:end + 12 * nv]))
    faces, off = [], end + 12 * nv
    for _ in range(nf):
        n = data[off]
        faces.append(struct.unpack_from('<%di' % n, data, off + 1))
        off += 1 + 4 * n
    return verts, faces


def read_bones(path):
    with open(path, 'rb') as f:
        n = struct.unpack('<Q', f.read(8))[0]
        header = json.loads(f.read(n))
        blob = f.read()
    t = header['bones']
    F, J = t['shape'][0], t['shape'][1]
    a, b = t['data_offsets']
    vals = struct.unpack('<%df' % (F * J * 12), blob[a:b])
    return [[vals[(fr * J + j) * 12:(fr * J + j + 1) * 12] for j in range(J)] for fr in range(F)]


def rot(b):
    return [[b[0], b[1], b[2]], [b[4], b[5], b[6]], [b[8], b[9], b[10]]]


def matmul_t(a, b):  # a^T b
    return [[sum(a[k][i] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def quat(m):  # rotation matrix -> (x, y, z, w)
    tr = m[0][0] + m[1][1] + m[2][2]
    if tr > 0:
        s = math.sqrt(tr + 1) * 2
        return [(m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s, s / 4]
    i = max(range(3), key=lambda k: m[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1 + m[i][i] - m[j][j] - m[k][k]) * 2
    q = [0, 0, 0, 0]
    q[i] = s / 4
    q[j] = (m[j][i] + m[i][j]) / s
    q[k] = (m[k][i] + m[i][k]) / s
    q[3] = (m[k][j] - m[j][k]) / s
    return q


def euler_zxy(m):  # R = Rz(a) Rx(b) Ry(c) -> degrees (a, b, c)
    b = math.asin(max(-1.0, min(1.0, m[2][1])))
    a = math.atan2(-m[0][1], m[1][1])
    c = math.atan2(-m[2][0], m[2][2])
    return [math.degrees(v) for v in (a, b, c)]


def write_bvh(path, sk, offsets, frames, fps):
    """frames: per frame (root position, [J] local rotation matrices)."""
    J = len(sk['joints'])
    children = [[k for k in range(J) if sk['parents'][k] == j] for j in range(J)]
    order, lines = [], []

    def joint(j, depth):
        order.append(j)
        pad = '  ' * depth
        lines.append('%s%s %s' % (pad, 'ROOT' if depth == 0 else 'JOINT', sk['joints'][j]))
        lines.append(pad + '{')
        lines.append(pad + '  OFFSET %.9g %.9g %.9g' % tuple(offsets[j]))
        lines.append(pad + '  CHANNELS ' + ('6 Xposition Yposition Zposition ' if depth == 0 else '3 ') +
                     'Zrotation Xrotation Yrotation')
        for k in children[j]:
            joint(k, depth + 1)
        if not children[j]:
            lines.append(pad + '  End Site')
            lines.append(pad + '  {')
            lines.append(pad + '    OFFSET 0 0 0')
            lines.append(pad + '  }')
        lines.append(pad + '}')

    joint(0, 0)
    assert order == list(range(J)), 'the skeleton is not in depth-first order'
    lines += ['MOTION', 'Frames: %d' % len(frames), 'Frame Time: %.9g' % (1.0 / fps)]
    for root, rots in frames:
        vals = list(root)
        for r in rots:
            vals += euler_zxy(r)
        lines.append(' '.join('%.9g' % v for v in vals))
    with open(path, 'w') as f:
        f.write('HIERARCHY\n' + '\n'.join(lines) + '\n')


def quat_to_matrix(q):
    x, y, z, w = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def write_text_mesh(path, verts, faces, ply):
    with open(path, 'w') as f:
        if ply:
            f.write('ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n'
                    'property float z\nelement face %d\nproperty list uchar int vertex_indices\n'
                    'end_header\n' % (len(verts), len(faces)))
            f.writelines('%.9g %.9g %.9g\n' % v for v in verts)
            f.writelines('3 %d %d %d\n' % tuple(t) for t in faces)
        else:
            f.writelines('v %.9g %.9g %.9g\n' % v for v in verts)
            f.writelines('f %d %d %d\n' % tuple(i + 1 for i in t) for t in faces)


def write_glb(path, verts, faces, scale=1.0, z_up=False):
    """A glb of one mesh; with scale != 1 or z_up, its node undoes them (see --glb-nodes)."""
    pos = b''.join(struct.pack('<3f', *v) for v in verts)
    idx = b''.join(struct.pack('<3I', *t) for t in faces)
    lo = [min(v[a] for v in verts) for a in range(3)]
    hi = [max(v[a] for v in verts) for a in range(3)]
    nodes = [{'mesh': 0}]
    if scale != 1.0 or z_up:
        h = math.sqrt(0.5)
        nodes = [{'name': 'root', 'children': [1], 'scale': [1.0 / scale] * 3},
                 {'name': 'mesh', 'mesh': 0, 'rotation': [-h, 0, 0, h] if z_up else [0, 0, 0, 1]}]
    gltf = {'asset': {'version': '2.0'}, 'scene': 0, 'scenes': [{'nodes': [0]}], 'nodes': nodes,
            'meshes': [{'primitives': [{'attributes': {'POSITION': 0}, 'indices': 1}]}],
            'buffers': [{'byteLength': len(pos) + len(idx)}],
            'bufferViews': [{'buffer': 0, 'byteLength': len(pos), 'target': 34962},
                            {'buffer': 0, 'byteOffset': len(pos), 'byteLength': len(idx), 'target': 34963}],
            'accessors': [{'bufferView': 0, 'componentType': 5126, 'count': len(verts), 'type': 'VEC3',
                           'min': lo, 'max': hi},
                          {'bufferView': 1, 'componentType': 5125, 'count': 3 * len(faces), 'type': 'SCALAR'}]}
    text = json.dumps(gltf).encode()
    text += b' ' * (-len(text) % 4)
    binary = pos + idx
    with open(path, 'wb') as f:
        f.write(struct.pack('<4sII', b'glTF', 2, 12 + 8 + len(text) + 8 + len(binary)))
        f.write(struct.pack('<I4s', len(text), b'JSON') + text)
        f.write(struct.pack('<I4s', len(binary), b'BIN\0') + binary)


def main():
    args = sys.argv[1:]
    src, out = args[0], args[1]
    scale = float(args[args.index('--scale') + 1]) if '--scale' in args else 1.0
    z_up, ply, names, bvh = '--z-up' in args, '--ply' in args, '--names' in args, '--bvh' in args
    glb, glb_nodes = '--glb' in args, '--glb-nodes' in args

    def conv(p):  # a point, scaled and turned
        x, y, z = (c * scale for c in p)
        return (x, -z, y) if z_up else (x, y, z)

    def conv_quat(q):  # the same turn applied to a rotation: u q u^-1, u = +90 degrees about X
        if not z_up:
            return q
        x, y, z, w = q
        return [x, -z, y, w]

    meta = json.load(open(os.path.join(src, 'dataset.json')))
    sk = meta['skeleton']
    bones = read_bones(os.path.join(src, 'poses.safetensors'))
    os.makedirs(os.path.join(out, 'meshes'), exist_ok=True)
    frames = []
    for fr, B in enumerate(bones):
        name = 'scan_%03d' % fr if names else '%06d' % fr
        verts, faces = read_ply(os.path.join(src, 'frames', '%06d.ply' % fr))
        path = os.path.join(out, 'meshes', name + ('.ply' if ply else '.glb' if glb else '.obj'))
        if glb:
            if glb_nodes:
                write_glb(path, [conv(v) for v in verts], faces, scale, z_up)
            else:
                write_glb(path, [conv(v) for v in verts], faces)
        else:
            write_text_mesh(path, [conv(v) for v in verts], faces, ply)
        rots = []
        for j, p in enumerate(sk['parents']):
            r = rot(B[j]) if p < 0 else matmul_t(rot(B[p]), rot(B[j]))
            rots.append(conv_quat(quat(r)))
        r0, b0 = sk['rest'][0], B[0]
        root = [b0[4 * a] * r0[0] + b0[4 * a + 1] * r0[1] + b0[4 * a + 2] * r0[2] + b0[4 * a + 3] for a in range(3)]
        frame = {'root': list(conv(root)), 'rotations': rots}
        if names:
            frame = {'name': name, **frame}
        frames.append(frame)
    poses = {'format': 'ins-poses-1', 'fps': meta.get('fps', 30), 'rotation': 'quaternion',
             'skeleton': {'joints': sk['joints'], 'parents': sk['parents'],
                          'rest': [list(conv(r)) for r in sk['rest']]},
             'frames': frames}
    with open(os.path.join(out, 'poses.json'), 'w') as f:
        json.dump(poses, f)
    if bvh:
        rest = poses['skeleton']['rest']
        offsets = [[r[a] - (rest[p][a] if p >= 0 else 0) for a in range(3)]
                   for r, p in zip(rest, sk['parents'])]
        write_bvh(os.path.join(out, 'motion.bvh'), sk, offsets,
                  [(fr['root'], [quat_to_matrix(q) for q in fr['rotations']]) for fr in frames], poses['fps'])


if __name__ == '__main__':
    main()
