"""Checks the cager add-on inside headless Blender.

Run by run_addon_test.sh as
    blender --background --factory-startup --python-exit-code 1 \
        --python check_addon.py -- ZIP CAGER WORK
where WORK holds a `cager demo` output (WORK/demo) and the CLI's weights of
the demo's points in its cage (WORK/W.npy, cager coords).

1. The add-on installs from its zip and enables.
2. An animated object (the demo's bar, animated by a Mesh Cache modifier: a
   modifier animation, which Encode bakes) is encoded against the demo's cage.
3. Decode without an edit gives the positions that `cager decode` gives from
   the encode's own cages.pc2.
4. One cage vertex j moved by d at one frame t (in edit mode, on that frame's
   shape key, Decode run from edit mode): the decoded frame t moves by
   W[:, j] d (the decode is linear, P_t = W C_t), to float32 rounding, and
   every other frame stays as it was, bit for bit.
5. PC2/MDD, glTF and .cager out and back in through the add-on's operators.
6. Blender's own Mesh Deform modifier, bound to the reference cage and driven
   by the cage animation, is measured against cager's decode (printed).
7. A cylinder made here, animated by a keyed bend modifier and a keyed shape
   key, encodes with an automatic cage and decodes close to its bake.
"""
import os
import subprocess
import sys

import bmesh
import bpy
import numpy as np
from mathutils import Vector


def check_files(cager_addon, work, cage, decoded_obj, frames, diag):
    scene = bpy.context.scene
    # PC2 and MDD out: the decoded object baked over the scene range.
    bpy.context.view_layer.objects.active = decoded_obj
    for ext, read in (("pc2", cager_addon.read_pc2), ("mdd", cager_addon.read_mdd)):
        path = os.path.join(work, f"exported.{ext}")
        assert bpy.ops.cager.export_cache(filepath=path) == {"FINISHED"}, f"export {ext}"
        assert np.array_equal(read(path), frames), f"the exported {ext} differs from the decoded frames"
    # MDD in: a fresh mesh plays it.
    fresh = cager_addon.object_from_obj(bpy.context, os.path.join(cage["cager_dir"], "reference.obj"), "mdd in")
    bpy.context.view_layer.objects.active = fresh
    assert bpy.ops.cager.import_cache(filepath=os.path.join(work, "exported.mdd")) == {"FINISHED"}
    t = frames.shape[0] - 1
    scene.frame_set(scene.frame_start + t)
    shown = cager_addon.mesh_coords(fresh.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh())
    assert np.array_equal(shown, frames[t]), "the imported MDD does not play its frames"
    print("ok PC2 and MDD out, MDD in")
    # glTF out (cager decode) and in (Blender's importer, numpy.bool restored).
    bpy.context.view_layer.objects.active = cage
    glb = os.path.join(work, "edited.glb")
    assert bpy.ops.cager.export_gltf(filepath=glb) == {"FINISHED"}
    # Blender's own importer too (File > Import): enabling the add-on mended numpy.bool.
    for importer in (bpy.ops.cager.import_gltf, bpy.ops.import_scene.gltf):
        known = set(bpy.data.objects)
        assert importer(filepath=glb) == {"FINISHED"}, f"glTF import failed ({importer.idname()})"
        imported = [o for o in bpy.data.objects if o not in known and o.type == "MESH"]
        assert imported and imported[0].data.shape_keys is not None, "the glTF has no morph targets in Blender"
        targets = len(imported[0].data.shape_keys.key_blocks) - 1
        assert targets in (frames.shape[0], frames.shape[0] - 1), f"{targets} morph targets"
        print(f"ok glTF out and in by {importer.idname()} ({targets} morph targets)")
    # .cager out (the edited cages, packed) and in (unpacked into a mesh playing its frames).
    bpy.context.view_layer.objects.active = cage
    packed = os.path.join(work, "edited.cager")
    assert bpy.ops.cager.export_cager(filepath=packed) == {"FINISHED"}
    known = set(bpy.data.objects)
    assert bpy.ops.cager.import_cager(filepath=packed) == {"FINISHED"}
    unpacked = [o for o in bpy.data.objects if o not in known][0]
    got = cager_addon.read_pc2(unpacked.modifiers["cager cache"].filepath)
    assert got.shape == frames.shape, f"the .cager holds {got.shape}, expected {frames.shape}"
    err = float(np.linalg.norm(got - frames, axis=2).max()) / diag
    assert err < 0.01, f"the .cager round trip is off by {err:.3e} of the diagonal"
    print(f"ok .cager out and in ({os.path.getsize(packed)} bytes, max error {err:.2e} of the diagonal)")


def main():
    zip_path, cager, work = sys.argv[sys.argv.index("--") + 1:][:3]
    demo = os.path.join(work, "demo")
    bpy.ops.wm.read_factory_settings(use_empty=True)

    # 1. Install and enable.
    bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
    bpy.ops.preferences.addon_enable(module="cager_addon")
    import cager_addon
    prefs = bpy.context.preferences.addons["cager_addon"].preferences
    prefs.cager_path = cager
    assert hasattr(bpy.ops.cager, "encode"), "the add-on's operators are not registered"
    print("ok installed", zip_path)

    # 2. An animated object: the demo's bar playing its point cache.
    scene = bpy.context.scene
    frames_in = cager_addon.read_pc2(os.path.join(demo, "input", "bar.pc2"))
    scene.frame_start, scene.frame_end = 1, frames_in.shape[0]
    bar = cager_addon.object_from_obj(bpy.context, os.path.join(demo, "input", "bar.obj"), "bar")
    cager_addon.play_point_cache(bar, os.path.join(demo, "input", "bar.pc2"), "PC2", 1)
    bpy.context.view_layer.objects.active = bar
    bar["cager_dir"] = os.path.join(work, "addon")
    os.makedirs(bar["cager_dir"], exist_ok=True)
    result = bpy.ops.cager.encode(cage=os.path.join(demo, "input", "cage.obj"))
    assert result == {"FINISHED"}, f"encode: {result}"
    cage = bpy.data.objects[bar["cager_cage"]]
    cages = cager_addon.cage_animation(cage)
    assert cages.shape[0] == frames_in.shape[0], f"{cages.shape[0]} cages for {frames_in.shape[0]} frames"
    # The baked frames are the input frames, and the cage at frame t evaluates to its shape key.
    baked = cager_addon.read_pc2(os.path.join(bar["cager_dir"], "animation.pc2"))
    assert np.array_equal(baked, frames_in), "the baked animation differs from the point cache it plays"
    t_check = cages.shape[0] // 2
    scene.frame_set(1 + t_check)
    evaluated = cage.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
    # Blender mixes basis + 1 x (key - basis): the key's positions up to float32 rounding.
    shown_err = float(np.abs(cager_addon.mesh_coords(evaluated) - cages[t_check]).max())
    assert shown_err <= 4 * np.finfo(np.float32).eps * float(np.abs(cages).max()), \
        f"the cage object shows its frame's cage give or take {shown_err}"
    print(f"ok encoded {cages.shape[0]} frames, {cages.shape[1]} cage vertices")

    # 3. Decode equals the CLI's decode.
    bpy.context.view_layer.objects.active = cage
    assert bpy.ops.cager.decode() == {"FINISHED"}
    decoded_obj = bpy.data.objects[cage["cager_decoded"]]
    before = cager_addon.read_pc2(decoded_obj["cager_decoded"])
    folder = bar["cager_dir"]
    cli_out = os.path.join(work, "cli_decoded.pc2")
    subprocess.run([cager, "decode", "--mesh", os.path.join(folder, "reference.obj"),
                    "--cages", os.path.join(folder, "encoded", "cages.pc2"), "-o", cli_out, "--quiet"], check=True)
    cli = cager_addon.read_pc2(cli_out)
    assert np.array_equal(before, cli), f"the add-on's decode differs from the CLI's by {np.abs(before - cli).max()}"
    scene.frame_set(1 + t_check)
    shown = decoded_obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
    assert np.array_equal(cager_addon.mesh_coords(shown), before[t_check]), \
        "the decoded object does not play its frames"
    print(f"ok decode equals the CLI's ({before.shape[0]} frames, {before.shape[1]} points)")

    # 4. Edit one cage vertex at one frame.
    W = np.load(os.path.join(work, "W.npy"))
    assert W.shape == (before.shape[1], cages.shape[1]), f"W is {W.shape}"
    t, j = cages.shape[0] // 3, cages.shape[1] // 2
    d = np.array([0.05, -0.03, 0.08], dtype=np.float32) * np.float32(np.ptp(cages[0], axis=0).max())
    # As an artist does: edit mode on the frame's shape key, move the vertex, Decode.
    key_blocks = cage.data.shape_keys.key_blocks
    block = key_blocks[f"{cager_addon.FRAME_KEY}{t}"]
    cage.select_set(True)
    cage.active_shape_key_index = key_blocks.find(block.name)
    bpy.ops.object.mode_set(mode="EDIT")
    edit = bmesh.from_edit_mesh(cage.data)
    edit.verts.ensure_lookup_table()
    edit.verts[j].co += Vector(d.tolist())
    bmesh.update_edit_mesh(cage.data)
    assert bpy.ops.cager.decode() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    edited = cager_addon.cage_animation(cage)
    changed = np.argwhere(edited != cages)
    assert set(map(tuple, changed[:, :2])) == {(t, j)}, f"the edit changed cage entries {changed.tolist()}"
    moved = edited[t, j] - cages[t, j]
    after = cager_addon.read_pc2(decoded_obj["cager_decoded"])
    others = [s for s in range(after.shape[0]) if s != t]
    assert np.array_equal(after[others], before[others]), "an edit at one frame changed other frames"
    change = after[t].astype(np.float64) - before[t]
    expected = W[:, j:j + 1] * moved.astype(np.float64)[None, :]
    scale = float(np.abs(before[t]).max())
    err = float(np.abs(change - expected).max())
    # Both decodes round to float32 (positions of size `scale`): a few ulps.
    tol = 4 * np.finfo(np.float32).eps * scale
    assert err <= tol, f"the edit moved frame {t} by W[:, j] d give or take {err:.3e} (tolerance {tol:.3e})"
    assert float(np.abs(change).max()) > 100 * tol, "the edit did not move the mesh"
    print(f"ok edit of cage vertex {j} at frame {t} by {moved}: frame {t} moved by W[:, {j}] d "
          f"(max deviation {err:.2e}, tolerance {tol:.2e}; largest move {np.abs(change).max():.3e}); "
          f"{len(others)} other frames unchanged")

    # 5. The file operators, on the edited animation.
    check_files(cager_addon, work, cage, decoded_obj, after, diag=float(np.linalg.norm(np.ptp(after[0], axis=0))))

    # 6. Blender's Mesh Deform modifier driven by the same cage animation (the unedited one).
    block.data[j].co = tuple(cages[t, j])
    diag = float(np.linalg.norm(np.ptp(before[0], axis=0)))
    for precision in (5, 6):  # 5: Blender's default
        bpy.context.view_layer.objects.active = cage
        assert bpy.ops.cager.mesh_deform(precision=precision) == {"FINISHED"}, "Mesh Deform"
        target = bpy.data.objects[cage["cager_mesh_deform"]]
        mod = target.modifiers["cager mesh deform"]
        assert mod.is_bound, "Mesh Deform did not bind"
        errs = []
        for s in range(before.shape[0]):
            scene.frame_set(1 + s)
            m = target.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
            errs.append(np.linalg.norm(cager_addon.mesh_coords(m) - before[s], axis=1) / diag)
        errs = np.stack(errs)
        print(f"mesh deform vs cager decode: mean {errs.mean():.3e}, max {errs.max():.3e} of the diagonal "
              f"({errs.shape[0]} frames, precision {mod.precision})")
        target.hide_render = target.hide_viewport = True
    check_auto_cage(cager_addon, cager)


def check_auto_cage(cager_addon, cager):
    """A Blender-made object animated by a keyed modifier (a bend) and a keyed
    shape key, encoded with a cage the tool builds (--cage auto)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.preferences.addon_enable(module="cager_addon")
    bpy.context.preferences.addons["cager_addon"].preferences.cager_path = cager
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 24
    bpy.ops.mesh.primitive_cylinder_add(vertices=24, depth=4, radius=0.5)
    obj = bpy.context.active_object
    obj.shape_key_add(name="Basis")
    bulge = obj.shape_key_add(name="bulge")
    for v in bulge.data:
        v.co.x *= 1.3
    for f, value in ((1, 0.0), (24, 1.0)):
        bulge.value = value
        bulge.keyframe_insert("value", frame=f)
    obj.modifiers.new("subdivide", "SUBSURF").levels = 2
    bend = obj.modifiers.new("bend", "SIMPLE_DEFORM")
    bend.deform_method, bend.deform_axis = "BEND", "Z"
    for f, angle in ((1, 0.0), (24, 1.2)):
        bend.angle = angle
        bend.keyframe_insert("angle", frame=f)
    assert bpy.ops.cager.encode(cage="auto", cage_vertices=60) == {"FINISHED"}, "encode --cage auto"
    cage = bpy.data.objects[obj["cager_cage"]]
    bpy.context.view_layer.objects.active = cage
    assert bpy.ops.cager.decode() == {"FINISHED"}
    baked = cager_addon.read_pc2(os.path.join(obj["cager_dir"], "animation.pc2"))
    assert not np.allclose(baked[0], baked[-1]), "the modifier and shape key did not animate the bake"
    decoded = cager_addon.read_pc2(bpy.data.objects[cage["cager_decoded"]]["cager_decoded"])
    diag = float(np.linalg.norm(np.ptp(baked[0], axis=0)))
    err = np.linalg.norm(decoded - baked, axis=2) / diag
    print(f"ok auto cage of {len(cage.data.vertices)} vertices for a bent, bulging cylinder "
          f"({baked.shape[1]} points, {baked.shape[0]} frames): decode off the bake by mean {err.mean():.2e}, "
          f"max {err.max():.2e} of the diagonal")
    assert err.max() < 0.02, "the auto cage's decode is far from the animation"


try:
    main()
except AssertionError as e:
    print(f"FAILED: {e}")
    sys.exit(1)
