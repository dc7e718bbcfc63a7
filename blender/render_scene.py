"""Renders the add-on's scene headless: the demo's bar encoded by the add-on,
its cage (wireframe) at one frame with one vertex edited, and the mesh decoded
from it. Writes docs/figures/blender_scene.png.

    cager demo -o DEMO
    blender --background --factory-startup --python blender/render_scene.py -- \
        build/cager_blender_addon.zip build/cager DEMO docs/figures/blender_scene.png
"""
import os
import sys

import bpy
import numpy as np
from mathutils import Vector

zip_path, cager, demo, png = sys.argv[sys.argv.index("--") + 1:][:4]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.preferences.addon_install(filepath=os.path.abspath(zip_path), overwrite=True)
bpy.ops.preferences.addon_enable(module="cager_addon")
import cager_addon  # noqa: E402

bpy.context.preferences.addons["cager_addon"].preferences.cager_path = os.path.abspath(cager)
scene = bpy.context.scene
frames = cager_addon.read_pc2(os.path.join(demo, "input", "bar.pc2"))
scene.frame_start, scene.frame_end = 1, frames.shape[0]
bar = cager_addon.object_from_obj(bpy.context, os.path.join(demo, "input", "bar.obj"), "bar")
cager_addon.play_point_cache(bar, os.path.join(demo, "input", "bar.pc2"), "PC2", 1)
bpy.context.view_layer.objects.active = bar
assert bpy.ops.cager.encode(cage=os.path.join(demo, "input", "cage.obj")) == {"FINISHED"}
cage = bpy.data.objects[bar["cager_cage"]]
# The artist's edit: pull one cage vertex outward at the shown frame.
t = frames.shape[0] // 3
cages = cager_addon.cage_animation(cage)
block = cage.data.shape_keys.key_blocks[f"{cager_addon.FRAME_KEY}{t}"]
j = int(np.argmax(cages[t][:, 2]))
size = float(np.ptp(cages[0], axis=0).max())
block.data[j].co = tuple(cages[t, j] + np.array([0.0, 0.0, 0.12 * size]))
bpy.context.view_layer.objects.active = cage
assert bpy.ops.cager.decode() == {"FINISHED"}
decoded = bpy.data.objects[cage["cager_decoded"]]
bar.hide_render = True
scene.frame_set(1 + t)

# Materials: the decoded mesh in clay, the cage as orange wires.
wire = cage.modifiers.new("wire", "WIREFRAME")
wire.thickness = 0.006 * size
for obj, color in ((decoded, (0.75, 0.75, 0.78, 1.0)), (cage, (1.0, 0.45, 0.05, 1.0))):
    mat = bpy.data.materials.new(obj.name)
    mat.diffuse_color = color
    obj.data.materials.append(mat)

scene.render.engine = "BLENDER_WORKBENCH"
shading = scene.display.shading
shading.light = "STUDIO"
shading.color_type = "MATERIAL"
shading.show_cavity = True
scene.render.resolution_x, scene.render.resolution_y = 960, 600
scene.render.film_transparent = False
world = bpy.data.worlds.new("world")
scene.world = world
world.color = (1.0, 1.0, 1.0)

shown = cager_addon.cage_animation(cage)[t]
lo, hi = shown.min(axis=0), shown.max(axis=0)
center = Vector(((lo + hi) / 2).tolist())
extent = float(np.linalg.norm(hi - lo))
cam_data = bpy.data.cameras.new("camera")
cam = bpy.data.objects.new("camera", cam_data)
scene.collection.objects.link(cam)
direction = Vector((0.55, -1.0, 0.45)).normalized()
cam.location = center + direction * extent * 1.25
cam.rotation_euler = (center - cam.location).to_track_quat("-Z", "Y").to_euler()
cam_data.lens = 35
cam_data.clip_end = extent * 10
scene.camera = cam
scene.render.filepath = os.path.abspath(png)
bpy.ops.render.render(write_still=True)
print(f"wrote {png}: frame {t}, cage vertex {j} moved by {0.12 * size:.3g} along z")
