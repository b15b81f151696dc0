# Blender (headless) imports a rig-glb and checks what an artist gets: one armature with
# the rig's joints, the skinned mesh (armature modifier, a vertex group per used joint),
# shape keys for the correctives, and an action spanning the motion's frames.
# With PLY_DIR (ins export --format ply of the same motion: the INS repose of each frame),
# the mesh Blender deforms at frames 0, 10 and 20 must be that repose within 10 mm.
# Run: blender -b --factory-startup --python-exit-code 1 -P blender_import_rig.py -- \
#          FILE.glb JOINTS FRAMES FPS TARGETS [PLY_DIR]
import sys

import numpy

# Blender 3.4's glTF add-on uses numpy.bool, removed in NumPy 1.24 (Debian 12's); fixed in
# Blender 3.5. Alias it before the add-on is imported.
if not hasattr(numpy, 'bool'):
    numpy.bool = numpy.bool_

import bpy  # noqa: E402

args = sys.argv[sys.argv.index('--') + 1:]
path, joints, frames, fps, targets = args[:5]
ply_dir = args[5] if len(args) > 5 else None
joints, frames, fps, targets = int(joints), int(frames), float(fps), int(targets)


def check(cond, what):
    if not cond:
        print(f'blender_import_rig: {what}')
        sys.exit(1)


bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = int(round(fps))  # keys land on whole frames
bpy.ops.import_scene.gltf(filepath=path)
armatures = [o for o in bpy.data.objects if o.type == 'ARMATURE']
meshes = [o for o in bpy.data.objects if o.type == 'MESH']
check(len(armatures) == 1, f'{len(armatures)} armatures')
check(len(meshes) == 1, f'{len(meshes)} meshes')
arm, mesh = armatures[0], meshes[0]
check(len(arm.data.bones) == joints, f'{len(arm.data.bones)} bones, not {joints}')
mods = [m for m in mesh.modifiers if m.type == 'ARMATURE']
check(len(mods) == 1 and mods[0].object == arm, 'the mesh is not skinned to the armature')
check(len(mesh.vertex_groups) >= 2, f'{len(mesh.vertex_groups)} vertex groups')
keys = mesh.data.shape_keys
n_keys = len(keys.key_blocks) - 1 if keys else 0  # less the basis
check(n_keys == targets, f'{n_keys} shape keys, not {targets}')
check(len(mesh.data.uv_layers) >= 1, 'no UVs')
check(any(m and m.node_tree and any(n.type == 'TEX_IMAGE' for n in m.node_tree.nodes)
          for m in mesh.data.materials), 'no image texture in the material')
if frames:
    ad = arm.animation_data
    check(ad is not None and ad.action is not None, 'no action on the armature')
    start, end = ad.action.frame_range
    # keys at k / fps for k = 0 .. frames (the closing key): frames + 1 keys
    span = end - start
    print(f'blender_import_rig: action {ad.action.name!r} frames {start}..{end} at {scene.render.fps} fps')
    check(abs(span - frames) < 0.01, f'the action spans {span} frames, not {frames}')
    if targets:
        kd = keys.animation_data
        check(kd is not None and kd.action is not None, 'no shape-key action')
        ks, ke = kd.action.frame_range
        check(abs((ke - ks) - frames) < 0.01, f'the shape-key action spans {ke - ks} frames')


def read_ply(file):
    """Positions [V, 3] of a binary little-endian PLY whose vertices are float x, y, z
    (and maybe more floats)."""
    data = open(file, 'rb').read()
    end = data.index(b'end_header\n') + len(b'end_header\n')
    header = data[:end].decode().split('\n')
    n = next(int(l.split()[2]) for l in header if l.startswith('element vertex'))
    props, inside = [], False
    for l in header:
        if l.startswith('element'):
            inside = l.startswith('element vertex')
        elif l.startswith('property') and inside:
            check(l.split()[1] == 'float', f'{file}: vertex property {l}')
            props.append(l.split()[2])
    v = numpy.frombuffer(data, '<f4', n * len(props), end).reshape(n, len(props))
    return v[:, [props.index('x'), props.index('y'), props.index('z')]].astype(float)


if ply_dir and frames:
    for f in (0, 10, 20):
        want = read_ply(f'{ply_dir}/frame_{f:06d}.ply')
        want = numpy.stack([want[:, 0], -want[:, 2], want[:, 1]], axis=1)  # glTF +Y up -> Blender +Z up
        scene.frame_set(f)
        ev = mesh.evaluated_get(bpy.context.evaluated_depsgraph_get())
        mw = numpy.array(mesh.matrix_world)
        co = numpy.array([v.co for v in ev.data.vertices], float)
        co = co @ mw[:3, :3].T + mw[:3, 3]
        check(co.shape == want.shape, f'{co.shape[0]} vertices in Blender, {want.shape[0]} in the repose')
        d = numpy.linalg.norm(co - want, axis=1)
        print(f'blender_import_rig: frame {f}: Blender\'s skinned mesh to the INS repose: mean {1000 * d.mean():.3f} mm, '
              f'max {1000 * d.max():.3f} mm')
        check(d.max() < 0.01, f'frame {f}: Blender shows the mesh up to {d.max()} from the INS repose')

print(f'blender_import_rig: ok: {joints} bones, {len(mesh.data.vertices)} vertices, {n_keys} shape keys')
