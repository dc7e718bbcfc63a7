"""Checks, inside Blender, that Blender reads cager's outputs as cager wrote them.

Run by run_blender_test.sh as
    blender --background --factory-startup --python-exit-code 1 \
        --python check_in_blender.py -- WORK
where WORK holds a `cager demo` output and the files that script decoded.

For each point cache (PC2 and MDD, the two formats of Blender's Mesh Cache
modifier) the mesh is built from its OBJ in file order (Blender's OBJ
importer may split vertices; the point cache is indexed by file order), the
modifier plays the cache, and the evaluated vertices of several frames must
equal the positions cager wrote, read back here with struct. A glTF file, when
present, must import as a mesh with one morph target per frame and an
animation over the whole sequence.
"""
import os
import struct
import sys

import bpy


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                verts.append(tuple(float(x) for x in parts[1:4]))
            elif parts[0] == "f":
                faces.append(tuple(int(p.split("/")[0]) - 1 for p in parts[1:]))
    return verts, faces


def read_pc2(path):
    with open(path, "rb") as f:
        data = f.read()
    magic, version, points, start, rate, frames = struct.unpack_from("<12siiffi", data, 0)
    assert magic == b"POINTCACHE2\0", f"{path}: not a PC2 file"
    values = struct.unpack_from(f"<{points * frames * 3}f", data, 32)
    return [[values[(t * points + i) * 3:(t * points + i) * 3 + 3] for i in range(points)]
            for t in range(frames)]


def read_mdd(path):
    with open(path, "rb") as f:
        data = f.read()
    frames, points = struct.unpack_from(">ii", data, 0)
    offset = 8 + 4 * frames
    values = struct.unpack_from(f">{points * frames * 3}f", data, offset)
    return [[values[(t * points + i) * 3:(t * points + i) * 3 + 3] for i in range(points)]
            for t in range(frames)]


def fresh_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def check_mesh_cache(obj_path, cache_path, cache_format, expected):
    fresh_scene()
    verts, faces = read_obj(obj_path)
    mesh = bpy.data.meshes.new("cager")
    mesh.from_pydata(verts, [], faces)
    obj = bpy.data.objects.new("cager", mesh)
    bpy.context.scene.collection.objects.link(obj)
    mod = obj.modifiers.new("cache", "MESH_CACHE")
    mod.cache_format = cache_format
    mod.filepath = cache_path
    mod.time_mode = "FRAME"
    mod.play_mode = "CUSTOM"
    mod.interpolation = "NONE"
    frames = len(expected)
    worst = 0.0
    for t in sorted({0, 1, frames // 2, frames - 1}):
        mod.eval_frame = float(t)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        depsgraph.update()
        evaluated = obj.evaluated_get(depsgraph).to_mesh()
        assert len(evaluated.vertices) == len(expected[t]), (
            f"{cache_path}: Blender shows {len(evaluated.vertices)} vertices, expected {len(expected[t])}")
        for v, e in zip(evaluated.vertices, expected[t]):
            worst = max(worst, max(abs(v.co[k] - e[k]) for k in range(3)))
        obj.evaluated_get(depsgraph).to_mesh_clear()
    scale = max(max(abs(c) for c in p) for p in expected[0]) or 1.0
    assert worst <= 1e-6 * scale, f"{cache_path}: Blender's positions differ by {worst}"
    print(f"ok {os.path.basename(cache_path)}: {frames} frames, {len(verts)} points, max diff {worst:.2e}")


def check_gltf(path, frames):
    fresh_scene()
    # Blender 3.4's glTF importer still uses numpy.bool, an alias that NumPy
    # 1.24 (Debian 12) removed; restore it for that importer.
    import numpy
    if not hasattr(numpy, "bool"):
        numpy.bool = bool
    bpy.ops.import_scene.gltf(filepath=path)
    meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
    assert meshes, f"{path}: no mesh imported"
    keys = meshes[0].data.shape_keys
    assert keys is not None, f"{path}: no morph targets imported"
    targets = len(keys.key_blocks) - 1  # the basis is not a target
    assert targets >= 1, f"{path}: no morph targets"
    actions = list(bpy.data.actions)
    assert actions, f"{path}: no animation imported"
    start, end = actions[0].frame_range
    print(f"ok {os.path.basename(path)}: {targets} morph targets, animation frames {start:g}..{end:g}")
    assert end > start, f"{path}: the animation has no length"
    if frames is not None:
        assert targets in (frames, frames - 1), f"{path}: {targets} morph targets for {frames} frames"


def main():
    work = sys.argv[sys.argv.index("--") + 1]
    demo = os.path.join(work, "demo")
    mesh_obj = os.path.join(demo, "input", "bar.obj")
    cage_obj = os.path.join(demo, "encoded", "cage.obj")
    cages = read_pc2(os.path.join(demo, "encoded", "cages.pc2"))
    check_mesh_cache(cage_obj, os.path.join(demo, "encoded", "cages.pc2"), "PC2", cages)
    decoded = read_pc2(os.path.join(demo, "decoded.pc2"))
    check_mesh_cache(mesh_obj, os.path.join(demo, "decoded.pc2"), "PC2", decoded)
    mdd = os.path.join(work, "decoded.mdd")
    check_mesh_cache(mesh_obj, mdd, "MDD", read_mdd(mdd))
    for name in ("decoded.glb", "cages.glb"):
        path = os.path.join(work, name)
        if os.path.isfile(path):
            check_gltf(path, len(decoded))


try:
    main()
except AssertionError as e:
    print(f"FAILED: {e}")
    sys.exit(1)
