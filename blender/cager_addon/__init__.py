"""cager for Blender: encode an animated mesh into a cage animation, edit the
cage, decode the mesh back, and read or write .cager, PC2/MDD and glTF.

Every computation runs in the `cager` command-line tool (next to this add-on,
in PATH, or the path set in the add-on's preferences); frames travel between
Blender and the tool as PC2 point caches, read and written here with numpy.

The cage animation is a cage object with one shape key per frame, each keyed
to 1 at its frame and 0 elsewhere, so the cage at frame t is exactly that
key's positions. Moving cage vertices in a frame's shape key and running
Decode rebuilds the mesh from the edited cages: the decoded mesh is an object
that plays the decoded point cache through a Mesh Cache modifier.
"""
import os
import shutil
import subprocess
import tempfile

import bpy
import numpy as np
from bpy.props import EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

bl_info = {
    "name": "cager",
    "author": "cager",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > cager",
    "description": "Cage animations from animated meshes (encode, edit the cage, decode)",
    "category": "Animation",
}

FRAME_KEY = "cager_frame_"


# ---------------------------------------------------------------- files

def write_pc2(path, frames, start=0.0, rate=1.0):
    """frames: (T, N, 3) array."""
    frames = np.ascontiguousarray(frames, dtype="<f4")
    t, n, _ = frames.shape
    header = np.zeros(1, dtype=[("magic", "S12"), ("version", "<i4"), ("points", "<i4"),
                                ("start", "<f4"), ("rate", "<f4"), ("frames", "<i4")])
    header[0] = (b"POINTCACHE2\0", 1, n, start, rate, t)
    with open(path, "wb") as f:
        f.write(header.tobytes())
        f.write(frames.tobytes())


def read_pc2(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:12] != b"POINTCACHE2\0":
        raise ValueError(f"{path}: not a PC2 file")
    n = int(np.frombuffer(data, dtype="<i4", count=1, offset=16)[0])
    t = int(np.frombuffer(data, dtype="<i4", count=1, offset=28)[0])
    return np.frombuffer(data, dtype="<f4", count=n * t * 3, offset=32).reshape(t, n, 3).copy()


def write_mdd(path, frames, fps=24.0):
    frames = np.ascontiguousarray(frames, dtype=">f4")
    t, n, _ = frames.shape
    with open(path, "wb") as f:
        f.write(np.array([t, n], dtype=">i4").tobytes())
        f.write((np.arange(t, dtype=">f4") / np.float32(fps)).astype(">f4").tobytes())
        f.write(frames.tobytes())


def read_mdd(path):
    with open(path, "rb") as f:
        data = f.read()
    t, n = (int(x) for x in np.frombuffer(data, dtype=">i4", count=2))
    return np.frombuffer(data, dtype=">f4", count=t * n * 3, offset=8 + 4 * t).reshape(t, n, 3).astype(np.float32)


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
    return np.array(verts, dtype=np.float64), faces


def write_obj(path, verts, faces):
    with open(path, "w") as f:
        for v in verts:
            f.write(f"v {v[0]:.9g} {v[1]:.9g} {v[2]:.9g}\n")
        for face in faces:
            f.write("f " + " ".join(str(i + 1) for i in face) + "\n")


# ---------------------------------------------------------------- Blender data

def mesh_coords(mesh):
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)


def mesh_faces(mesh):
    return [tuple(p.vertices) for p in mesh.polygons]


def object_from_obj(context, path, name):
    verts, faces = read_obj(path)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts.tolist(), [], faces)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    context.scene.collection.objects.link(obj)
    return obj


def bake_frames(context, obj):
    """The evaluated vertices of obj (every modifier, shape key and parent
    animation applied, in object space) at every frame of the scene's range."""
    scene = context.scene
    keep = scene.frame_current
    frames = []
    faces = None
    try:
        for f in range(scene.frame_start, scene.frame_end + 1):
            scene.frame_set(f)
            depsgraph = context.evaluated_depsgraph_get()
            evaluated = obj.evaluated_get(depsgraph)
            mesh = evaluated.to_mesh()
            if frames and len(mesh.vertices) != frames[0].shape[0]:
                raise RuntimeError(f"frame {f}: {len(mesh.vertices)} vertices, frame "
                                   f"{scene.frame_start} had {frames[0].shape[0]}: the topology must not change")
            frames.append(mesh_coords(mesh))
            if faces is None:
                faces = mesh_faces(mesh)
            evaluated.to_mesh_clear()
    finally:
        scene.frame_set(keep)
    return np.stack(frames), faces


def set_cage_animation(obj, cages, frame_start):
    """One shape key per frame, keyed to 1 at its frame and 0 at its neighbours."""
    obj.shape_key_clear()
    obj.shape_key_add(name="Basis", from_mix=False)
    key = obj.data.shape_keys
    for t, cage in enumerate(cages):
        block = obj.shape_key_add(name=f"{FRAME_KEY}{t}", from_mix=False)
        block.data.foreach_set("co", np.ascontiguousarray(cage, dtype=np.float32).ravel())
        f = frame_start + t
        for frame, value in ((f - 1, 0.0), (f, 1.0), (f + 1, 0.0)):
            block.value = value
            block.keyframe_insert("value", frame=frame)
        block.value = 0.0
    for fc in key.animation_data.action.fcurves:
        for p in fc.keyframe_points:
            p.interpolation = "CONSTANT"
    return key


def cage_animation(obj):
    """The (T, N, 3) cage animation stored in obj's frame shape keys."""
    if obj.mode == "EDIT":
        obj.update_from_editmode()  # the edit mesh's moves into the shape keys
    key = obj.data.shape_keys
    if key is None:
        raise RuntimeError(f"{obj.name} has no cage animation (no shape keys)")
    blocks = sorted((b for b in key.key_blocks if b.name.startswith(FRAME_KEY)),
                    key=lambda b: int(b.name[len(FRAME_KEY):]))
    n = len(obj.data.vertices)
    out = np.empty((len(blocks), n * 3), dtype=np.float32)
    for t, b in enumerate(blocks):
        b.data.foreach_get("co", out[t])
    return out.reshape(len(blocks), n, 3)


def play_point_cache(obj, path, cache_format, frame_start=1):
    mod = obj.modifiers.get("cager cache") or obj.modifiers.new("cager cache", "MESH_CACHE")
    mod.cache_format = cache_format
    mod.filepath = path
    mod.time_mode = "FRAME"
    mod.play_mode = "SCENE"
    mod.frame_start = float(frame_start)
    mod.interpolation = "NONE"
    return mod


# ---------------------------------------------------------------- the tool

def addon_prefs(context):
    addon = context.preferences.addons.get(__name__)
    return addon.preferences if addon else None


def find_cager(context):
    prefs = addon_prefs(context)
    if prefs and prefs.cager_path:
        return bpy.path.abspath(prefs.cager_path)
    here = os.path.join(os.path.dirname(__file__), "cager")
    if os.path.isfile(here) and os.access(here, os.X_OK):
        return here
    found = shutil.which("cager")
    if found:
        return found
    raise RuntimeError("the cager tool was not found: set its path in the add-on's preferences")


def run_cager(context, *args):
    cmd = [find_cager(context), *args]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr.strip() or proc.stdout.strip()}")
    return proc.stdout


def work_dir(obj):
    folder = obj.get("cager_dir")
    if not folder:
        folder = tempfile.mkdtemp(prefix="cager_")
        obj["cager_dir"] = folder
    return folder


def allow_numpy_bool():
    # Debian 12's Blender 3.4 glTF importer uses numpy.bool, an alias that
    # NumPy 1.24 removed; the builtin bool is what it meant.
    if not hasattr(np, "bool"):
        np.bool = bool


# ---------------------------------------------------------------- operators

class CAGER_OT_encode(bpy.types.Operator):
    """Bake the active mesh's animation over the scene range and encode it into a cage animation"""
    bl_idname = "cager.encode"
    bl_label = "Encode"
    bl_options = {"REGISTER", "UNDO"}

    cage: StringProperty(name="Cage", default="auto",
                         description="auto (build one), or the name of a mesh object, or an OBJ file")
    cage_vertices: IntProperty(name="Cage vertices", default=400, min=4)
    coords: EnumProperty(name="Coordinates", items=[("mvc", "Mean value", ""), ("green", "Green", ""),
                                                    ("harmonic", "Harmonic", "")], default="mvc")

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def execute(self, context):
        obj = context.active_object
        try:
            frames, faces = bake_frames(context, obj)
            folder = work_dir(obj)
            mesh_path = os.path.join(folder, "reference.obj")
            write_obj(mesh_path, frames[0], faces)
            anim_path = os.path.join(folder, "animation.pc2")
            write_pc2(anim_path, frames, start=context.scene.frame_start)
            cage_arg = self.cage
            if cage_arg != "auto":
                cage_obj = bpy.data.objects.get(cage_arg)
                if cage_obj is not None:
                    cage_arg = os.path.join(folder, "input_cage.obj")
                    write_obj(cage_arg, mesh_coords(cage_obj.data), mesh_faces(cage_obj.data))
                else:
                    cage_arg = bpy.path.abspath(cage_arg)
            out = os.path.join(folder, "encoded")
            run_cager(context, "encode", "--mesh", mesh_path, "--frames", anim_path, "--cage", cage_arg,
                      "--cage-vertices", str(self.cage_vertices), "--coords", self.coords,
                      "-o", out, "--quiet")
            cage = object_from_obj(context, os.path.join(out, "cage.obj"), f"{obj.name} cage")
            cage.display_type = "WIRE"
            cage.matrix_world = obj.matrix_world
            set_cage_animation(cage, read_pc2(os.path.join(out, "cages.pc2")), context.scene.frame_start)
            cage["cager_dir"] = folder
            cage["cager_coords"] = self.coords
            cage["cager_source"] = obj.name
            obj["cager_cage"] = cage.name
        except (RuntimeError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"encoded {frames.shape[0]} frames into {cage.name} "
                              f"({len(cage.data.vertices)} cage vertices)")
        return {"FINISHED"}


def cage_of(context):
    obj = context.active_object
    if obj is None:
        return None
    if obj.get("cager_source") is not None:
        return obj
    name = obj.get("cager_cage")
    return bpy.data.objects.get(name) if name else None


def corrections_of(encoded):
    """The --corrections arguments of a decode of cages edited out of the encode
    folder `encoded`: its coordinate corrections, when the encode made them."""
    path = os.path.join(encoded, "corrections.json")
    return ["--corrections", path] if os.path.exists(path) else []


class CAGER_OT_decode(bpy.types.Operator):
    """Rebuild the mesh from the (possibly edited) cage animation; the result plays as a point cache"""
    bl_idname = "cager.decode"
    bl_label = "Decode"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return cage_of(context) is not None

    def execute(self, context):
        cage = cage_of(context)
        try:
            folder = cage["cager_dir"]
            out = os.path.join(folder, "encoded")
            edited = os.path.join(folder, "edited_cages.pc2")
            write_pc2(edited, cage_animation(cage), start=context.scene.frame_start)
            decoded = os.path.join(folder, "decoded.pc2")
            mesh_path = os.path.join(folder, "reference.obj")
            run_cager(context, "decode", "--mesh", mesh_path, "--cage", os.path.join(out, "cage.obj"),
                      "--cages", edited, "--coords", cage.get("cager_coords", "mvc"), *corrections_of(out),
                      "-o", decoded, "--quiet")
            name = f"{cage['cager_source']} decoded"
            obj = bpy.data.objects.get(name)
            if obj is None:
                obj = object_from_obj(context, mesh_path, name)
                obj.matrix_world = cage.matrix_world
            play_point_cache(obj, decoded, "PC2", context.scene.frame_start)
            obj["cager_decoded"] = decoded
            cage["cager_decoded"] = obj.name
            context.view_layer.update()
        except (RuntimeError, ValueError, OSError, KeyError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"decoded into {obj.name}")
        return {"FINISHED"}


class CAGER_OT_mesh_deform(bpy.types.Operator):
    """Drive the reference mesh by the cage animation with Blender's own Mesh Deform modifier
(its own harmonic weights, an approximation of cager's decode)"""
    bl_idname = "cager.mesh_deform"
    bl_label = "Mesh Deform"
    bl_options = {"REGISTER", "UNDO"}

    precision: IntProperty(name="Precision", default=6, min=2, max=10,
                           description="Mesh Deform's bind grid resolution (2^precision)")

    @classmethod
    def poll(cls, context):
        return cage_of(context) is not None

    def execute(self, context):
        cage = cage_of(context)
        scene = context.scene
        keep = scene.frame_current
        try:
            folder = cage["cager_dir"]
            obj = object_from_obj(context, os.path.join(folder, "reference.obj"),
                                  f"{cage['cager_source']} mesh deform")
            obj.matrix_world = cage.matrix_world
            # Bound before the range, where every frame key is 0: the cage is its
            # basis, the reference cage the mesh was encoded in.
            scene.frame_set(scene.frame_start - 2)
            mod = obj.modifiers.new("cager mesh deform", "MESH_DEFORM")
            mod.object = cage
            mod.precision = self.precision
            with context.temp_override(object=obj, active_object=obj):
                bpy.ops.object.meshdeform_bind(modifier=mod.name)
            if not mod.is_bound:
                raise RuntimeError("Mesh Deform did not bind")
            cage["cager_mesh_deform"] = obj.name
        except (RuntimeError, KeyError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        finally:
            scene.frame_set(keep)
        return {"FINISHED"}


class CAGER_OT_export_cager(bpy.types.Operator, ExportHelper):
    """Write the active cage animation (edited or not) as a compressed .cager file"""
    bl_idname = "cager.export_cager"
    bl_label = "Export .cager"
    filename_ext = ".cager"
    filter_glob: StringProperty(default="*.cager", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return cage_of(context) is not None

    def execute(self, context):
        cage = cage_of(context)
        try:
            folder = cage["cager_dir"]
            out = os.path.join(folder, "encoded")
            # The packer encodes from frames: the decoded (edited) mesh animation,
            # against the same reference cage and coordinates, gives back these cages.
            bpy.ops.cager.decode()
            decoded = os.path.join(folder, "decoded.pc2")
            run_cager(context, "encode", "--mesh", os.path.join(folder, "reference.obj"), "--frames", decoded,
                      "--cage", os.path.join(out, "cage.obj"), "--coords", cage.get("cager_coords", "mvc"),
                      "-o", os.path.join(folder, "repacked"), "--pack", self.filepath, "--quiet")
        except (RuntimeError, ValueError, OSError, KeyError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        return {"FINISHED"}


class CAGER_OT_import_cager(bpy.types.Operator, ImportHelper):
    """Unpack a .cager file into its mesh, playing the rebuilt frames as a point cache"""
    bl_idname = "cager.import_cager"
    bl_label = "Import .cager"
    filename_ext = ".cager"
    filter_glob: StringProperty(default="*.cager", options={"HIDDEN"})

    def execute(self, context):
        try:
            folder = tempfile.mkdtemp(prefix="cager_")
            frames = os.path.join(folder, "frames.pc2")
            mesh = os.path.join(folder, "mesh.obj")
            run_cager(context, "unpack", self.filepath, "-o", frames, "--mesh-out", mesh, "--quiet")
            obj = object_from_obj(context, mesh, bpy.path.display_name_from_filepath(self.filepath))
            play_point_cache(obj, frames, "PC2", context.scene.frame_start)
        except (RuntimeError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        return {"FINISHED"}


class CAGER_OT_import_cache(bpy.types.Operator, ImportHelper):
    """Play a PC2 or MDD point cache on the active mesh (Mesh Cache modifier)"""
    bl_idname = "cager.import_cache"
    bl_label = "Import PC2/MDD"
    filter_glob: StringProperty(default="*.pc2;*.mdd", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def execute(self, context):
        fmt = "MDD" if self.filepath.lower().endswith(".mdd") else "PC2"
        play_point_cache(context.active_object, self.filepath, fmt, context.scene.frame_start)
        return {"FINISHED"}


class CAGER_OT_export_cache(bpy.types.Operator, ExportHelper):
    """Bake the active mesh over the scene range into a PC2 or MDD point cache"""
    bl_idname = "cager.export_cache"
    bl_label = "Export PC2/MDD"
    filename_ext = ".pc2"
    filter_glob: StringProperty(default="*.pc2;*.mdd", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def execute(self, context):
        try:
            frames, _ = bake_frames(context, context.active_object)
            if self.filepath.lower().endswith(".mdd"):
                write_mdd(self.filepath, frames, context.scene.render.fps)
            else:
                write_pc2(self.filepath, frames, start=context.scene.frame_start)
        except (RuntimeError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        return {"FINISHED"}


class CAGER_OT_export_gltf(bpy.types.Operator, ExportHelper):
    """Write the decoded (edited) mesh animation as a morph-target glTF (cager decode)"""
    bl_idname = "cager.export_gltf"
    bl_label = "Export glTF"
    filename_ext = ".glb"
    filter_glob: StringProperty(default="*.glb;*.gltf", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return cage_of(context) is not None

    def execute(self, context):
        cage = cage_of(context)
        try:
            folder = cage["cager_dir"]
            edited = os.path.join(folder, "edited_cages.pc2")
            write_pc2(edited, cage_animation(cage), start=context.scene.frame_start)
            run_cager(context, "decode", "--mesh", os.path.join(folder, "reference.obj"),
                      "--cage", os.path.join(folder, "encoded", "cage.obj"), "--cages", edited,
                      "--coords", cage.get("cager_coords", "mvc"), *corrections_of(os.path.join(folder, "encoded")),
                      "-o", self.filepath, "--quiet")
        except (RuntimeError, ValueError, OSError, KeyError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        return {"FINISHED"}


class CAGER_OT_import_gltf(bpy.types.Operator, ImportHelper):
    """Import a glTF file with Blender's importer (made to work with NumPy 1.24)"""
    bl_idname = "cager.import_gltf"
    bl_label = "Import glTF"
    filter_glob: StringProperty(default="*.glb;*.gltf", options={"HIDDEN"})

    def execute(self, context):
        allow_numpy_bool()
        return bpy.ops.import_scene.gltf(filepath=self.filepath)


class CAGER_PT_panel(bpy.types.Panel):
    bl_label = "cager"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "cager"

    def draw(self, context):
        col = self.layout.column(align=True)
        col.operator(CAGER_OT_encode.bl_idname)
        col.operator(CAGER_OT_decode.bl_idname)
        col.operator(CAGER_OT_mesh_deform.bl_idname)
        col.separator()
        col.label(text="Files")
        col.operator(CAGER_OT_import_cager.bl_idname)
        col.operator(CAGER_OT_export_cager.bl_idname)
        col.operator(CAGER_OT_import_cache.bl_idname)
        col.operator(CAGER_OT_export_cache.bl_idname)
        col.operator(CAGER_OT_import_gltf.bl_idname)
        col.operator(CAGER_OT_export_gltf.bl_idname)


class CagerPreferences(bpy.types.AddonPreferences):
    bl_idname = __name__
    cager_path: StringProperty(name="cager tool", subtype="FILE_PATH",
                               description="The cager executable (empty: next to the add-on, then PATH)")

    def draw(self, context):
        self.layout.prop(self, "cager_path")


CLASSES = (CagerPreferences, CAGER_OT_encode, CAGER_OT_decode, CAGER_OT_mesh_deform,
           CAGER_OT_export_cager, CAGER_OT_import_cager,
           CAGER_OT_import_cache, CAGER_OT_export_cache, CAGER_OT_export_gltf, CAGER_OT_import_gltf, CAGER_PT_panel)


def register():
    # Also File > Import > glTF 2.0, which runs Blender's importer directly.
    allow_numpy_bool()
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
