"""Renders one frame of decoded animations with their cages, side by side,
headless (Blender's Workbench engine): the decoded mesh in grey, the deformed
cage as an orange wire frame. For before/after figures of docs/figures.

    blender --background --factory-startup --python blender/render_frames.py -- \
        OUT.png FRAME  LABEL MESH.obj DECODED.pc2 CAGE.obj CAGES.pc2  [LABEL MESH ...]

FRAME counts from 0; FRAME:y (or :x, :z) names the shape's up axis. Each group of five is one panel, left to right. The view
looks along the axis in which the shape is thinnest, panels follow its longest. Each panel is rendered on its own
and the images put side by side, so a cage vertex flung far away stays in its own panel.
"""
import os
import struct
import sys
import tempfile

import bpy
import numpy as np
from mathutils import Matrix, Vector


def read_pc2(path):
    with open(path, "rb") as f:
        magic, _version, points, _start, _rate, samples = struct.unpack("<12siiffi", f.read(32))
        if not magic.startswith(b"POINTCACHE2"):
            raise SystemExit(f"{path}: not a PC2 file")
        data = np.frombuffer(f.read(), dtype="<f4")
    return data.reshape(samples, points, 3)


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                verts.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f":
                idx = [int(p.split("/")[0]) - 1 for p in parts[1:]]
                for k in range(1, len(idx) - 1):
                    faces.append((idx[0], idx[k], idx[k + 1]))
    return np.array(verts), faces


def material(name, rgba):
    m = bpy.data.materials.new(name)
    m.diffuse_color = rgba
    return m


def add_object(name, verts, faces, mat, wire=False):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(v) for v in verts], [], faces)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.data.materials.append(mat)
    if wire:
        mod = obj.modifiers.new("wire", "WIREFRAME")
        mod.thickness = wire
        mod.use_replace = True
    return obj


def main():
    args = sys.argv[sys.argv.index("--") + 1:]
    png, groups = args[0], args[2:]
    frame, _, up_name = args[1].partition(":")
    frame = int(frame)
    if len(groups) == 0 or len(groups) % 5 != 0:
        raise SystemExit("expected OUT.png FRAME and groups of LABEL MESH DECODED CAGE CAGES")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    grey = material("mesh", (0.72, 0.72, 0.75, 1.0))
    orange = material("cage", (1.0, 0.45, 0.05, 1.0))
    panels = []
    for g in range(0, len(groups), 5):
        label, mesh, decoded, cage, cages = groups[g:g + 5]
        _, faces = read_obj(mesh)
        points = read_pc2(decoded)[frame]
        _, cage_faces = read_obj(cage)
        cage_points = read_pc2(cages)[frame]
        panels.append((label, points, faces, cage_points, cage_faces))
    lo = np.min([p[1].min(axis=0) for p in panels], axis=0)
    hi = np.max([p[1].max(axis=0) for p in panels], axis=0)
    extent = hi - lo
    if up_name:
        up = "xyz".index(up_name)
        rest = [a for a in range(3) if a != up]
        depth, across = sorted(rest, key=lambda a: extent[a])
    else:
        depth, across = int(np.argmin(extent)), int(np.argmax(extent))
        up = 3 - depth - across
    step = 1.25 * extent[across]
    diag = float(np.linalg.norm(extent))
    objects = []  # each panel's objects
    for k, (label, points, faces, cage_points, cage_faces) in enumerate(panels):
        shift = np.zeros(3)
        shift[across] = k * step
        mesh_obj = add_object(f"{label} mesh", points + shift, faces, grey)
        cage_obj = add_object(f"{label} cage", cage_points + shift, cage_faces, orange, wire=0.0025 * diag)
        text = bpy.data.curves.new(f"{label} text", "FONT")
        text.body = label
        text.size = 0.032 * extent[across]
        t = bpy.data.objects.new(f"{label} label", text)
        scene.collection.objects.link(t)
        t.data.materials.append(material("text", (0.05, 0.05, 0.05, 1.0)))
        pos = (lo + hi) / 2 + shift
        pos[up] = hi[up] + 0.06 * extent[up] + 0.1 * extent[across]
        pos[across] -= 0.5 * extent[across]
        t.location = Vector(pos)
        objects.append((mesh_obj, cage_obj, t))
    # The camera: orthographic, along the thin axis, the shape's up axis up,
    # framing one panel and its label; it moves from panel to panel.
    e = [Vector([1.0 if i == a else 0.0 for i in range(3)]) for a in range(3)]
    z_cam = -e[depth]
    if e[up].cross(z_cam).dot(e[across]) < 0:
        z_cam = e[depth]
    x_cam = e[up].cross(z_cam)
    rotation = Matrix((x_cam, e[up], z_cam)).transposed()
    centre = (lo + hi) / 2
    centre[up] += 0.06 * extent[up] + 0.06 * extent[across]
    width = step
    height = 1.35 * extent[up] + 0.25 * extent[across]
    cam_data = bpy.data.cameras.new("camera")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = max(width, height)
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = Vector(centre) + 3.0 * diag * z_cam
    cam.rotation_euler = rotation.to_euler()
    for obj in scene.collection.objects:
        if obj.type == "FONT":
            obj.rotation_euler = cam.rotation_euler
    scene.camera = cam
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "MATERIAL"
    scene.render.resolution_x = 600
    scene.render.resolution_y = int(scene.render.resolution_x * height / width)
    scene.render.film_transparent = False
    bpy.context.scene.world = bpy.data.worlds.new("world")
    bpy.context.scene.world.color = (1.0, 1.0, 1.0)
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.compression = 100
    pixels = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(len(panels)):
            for j, group in enumerate(objects):
                for obj in group:
                    obj.hide_render = j != k
            c = centre.copy()
            c[across] += k * step
            cam.location = Vector(c) + 3.0 * diag * z_cam
            scene.render.filepath = os.path.join(tmp, f"panel{k}.png")
            bpy.ops.render.render(write_still=True)
            image = bpy.data.images.load(scene.render.filepath)
            w, h = image.size
            pixels.append(np.array(image.pixels[:], dtype=np.float32).reshape(h, w, 4))
    # Side by side (rows run bottom up in Blender's images, as in each panel).
    both = np.concatenate(pixels, axis=1)
    out = bpy.data.images.new("panels", width=both.shape[1], height=both.shape[0])
    out.pixels = both.ravel()
    out.filepath_raw = png
    out.file_format = "PNG"
    out.save()


main()
