"""Run inside Blender: the picture blender/render_frames.py wrote has one
600-pixel panel per group, side by side, and each panel shows its own mesh
(grey) and cage (orange) on the background.

    blender --background --factory-startup --python check_panels.py -- PNG PANELS
"""
import sys

import bpy
import numpy as np

args = sys.argv[sys.argv.index("--") + 1:]
png, panels = args[0], int(args[1])
image = bpy.data.images.load(png)
w, h = image.size
if w != 600 * panels or h < 100:
    raise SystemExit(f"{png}: {w} by {h} pixels, expected {600 * panels} wide")
rgb = np.array(image.pixels[:], dtype=np.float32).reshape(h, w, 4)[:, :, :3]
for k in range(panels):
    p = rgb[:, 600 * k:600 * (k + 1)]
    orange = ((p[:, :, 0] > p[:, :, 2] + 0.2) & (p[:, :, 0] > 0.4)).mean()
    grey = ((np.abs(p[:, :, 0] - p[:, :, 2]) < 0.05) & (p[:, :, 0] > 0.3) & (p[:, :, 0] < 0.75)).mean()
    if orange < 0.002 or grey < 0.01:
        raise SystemExit(f"{png}: panel {k} shows {orange:.4f} cage and {grey:.4f} mesh of its pixels")
    print(f"panel {k}: {100 * orange:.2f}% cage pixels, {100 * grey:.2f}% mesh pixels")
