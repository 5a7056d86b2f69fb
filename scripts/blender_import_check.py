"""Imports a glTF file in Blender (headless) and prints one JSON line of what an animator would see:
each mesh object with its shape keys, and each shape-key action with its keyed curves and key counts;
and every object whose rotation is animated, with its key count and largest turn in degrees.

    blender --background -noaudio --factory-startup --python scripts/blender_import_check.py -- FILE.glb

(-noaudio: no PulseAudio client, which would make a runtime folder in TMPDIR where none exists.)
"""

import json
import math
import sys

import bpy
import numpy

# Debian 12's Blender 3.4 glTF importer still calls numpy.bool, which its numpy 1.24 removed.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
meshes = []
for obj in bpy.data.objects:
    if obj.type != "MESH":
        continue
    keys = obj.data.shape_keys
    action = keys.animation_data.action if keys and keys.animation_data else None
    curves = {}
    if action:
        for fc in action.fcurves:
            name = fc.data_path.split('"')[1] if '"' in fc.data_path else fc.data_path
            curves[name] = {"keys": len(fc.keyframe_points), "max": max((k.co[1] for k in fc.keyframe_points), default=0.0)}
    meshes.append({
        "object": obj.name,
        "vertices": len(obj.data.vertices),
        "shape_keys": [k.name for k in keys.key_blocks][1:] if keys else [],
        "action": action.name if action else None,
        "curves": curves,
        "materials": [m.name for m in obj.data.materials if m],
    })
turning = {}
for obj in bpy.data.objects:
    action = obj.animation_data.action if obj.animation_data else None
    if not action:
        continue
    curves = [fc for fc in action.fcurves if fc.data_path == "rotation_quaternion"]
    if len(curves) != 4:
        continue
    keys = len(curves[0].keyframe_points)
    largest = 0.0
    for i in range(keys):
        w = curves[0].keyframe_points[i].co[1]
        largest = max(largest, 2.0 * math.degrees(math.acos(max(-1.0, min(1.0, abs(w))))))
    turning[obj.name] = {"type": obj.type, "keys": keys, "largest_deg": largest}
print("GDP_BLENDER " + json.dumps({"file": path, "meshes": meshes, "turning": turning,
                                   "images": [i.name for i in bpy.data.images]}))
