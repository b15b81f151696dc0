#!/usr/bin/env python3
"""Compares two datasets: the skeleton (names, parents, rest joints), the bone transforms
and every frame's mesh (vertex positions, faces). Exits 1 naming the first difference over
the tolerance (metres, and the same number for the bones' unitless rotation entries).

usage: compare_datasets.py A B [TOLERANCE]   (default 1e-5)
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from export_dataset import read_bones, read_ply  # noqa: E402


def fail(msg):
    print('compare: ' + msg)
    sys.exit(1)


def main():
    a, b = sys.argv[1], sys.argv[2]
    tol = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-5
    ma, mb = (json.load(open(os.path.join(d, 'dataset.json'))) for d in (a, b))
    if ma['frames'] != mb['frames']:
        fail('%d frames against %d' % (ma['frames'], mb['frames']))
    sa, sb = ma['skeleton'], mb['skeleton']
    if sa['joints'] != sb['joints'] or sa['parents'] != sb['parents']:
        fail('the skeletons differ')
    worst = max(abs(x - y) for ra, rb in zip(sa['rest'], sb['rest']) for x, y in zip(ra, rb))
    if worst > tol:
        fail('rest joints differ by %g' % worst)
    ba, bb = read_bones(os.path.join(a, 'poses.safetensors')), read_bones(os.path.join(b, 'poses.safetensors'))
    worst_bone = 0.0
    for f, (fa, fb) in enumerate(zip(ba, bb)):
        for j, (x, y) in enumerate(zip(fa, fb)):
            d = max(abs(p - q) for p, q in zip(x, y))
            worst_bone = max(worst_bone, d)
            if d > tol:
                fail('frame %d, bone %d differs by %g' % (f, j, d))
    worst_vertex = 0.0
    for f in range(ma['frames']):
        name = 'frames/%06d.ply' % f
        (va, ta), (vb, tb) = read_ply(os.path.join(a, name)), read_ply(os.path.join(b, name))
        if len(va) != len(vb) or ta != tb:
            fail('%s: other vertices or faces' % name)
        d = max(abs(p - q) for x, y in zip(va, vb) for p, q in zip(x, y))
        worst_vertex = max(worst_vertex, d)
        if d > tol:
            fail('%s: a vertex differs by %g' % (name, d))
    print('compare: equal within %g (bones %.2g, vertices %.2g)' % (tol, worst_bone, worst_vertex))


if __name__ == '__main__':
    main()
