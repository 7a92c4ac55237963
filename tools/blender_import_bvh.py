"""Import a BVH with Blender's own importer, headless, and check the armature and frame count.

    blender -b --factory-startup --python tools/blender_import_bvh.py -- FILE.bvh

Prints `BVH-IMPORT-OK bones=N frames=F` and exits 0, or exits 1. Blender 3.4 (Debian bookworm)
opens files with mode 'rU', which Python 3.11 removed: the shim below drops the 'U'.
"""
import builtins
import sys

import bpy

_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    return _open(file, mode.replace("U", ""), *args, **kwargs)


builtins.open = _open_without_u

path = sys.argv[sys.argv.index("--") + 1]
try:
    result = bpy.ops.import_anim.bvh(
        filepath=path, update_scene_fps=True, update_scene_duration=True
    )
except Exception as e:  # noqa: BLE001 - report any importer failure
    print("BVH-IMPORT-FAILED", e)
    sys.exit(1)
armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
if result != {"FINISHED"} or not armatures:
    print("BVH-IMPORT-FAILED", result)
    sys.exit(1)
with _open(path) as f:
    declared = int(next(line for line in f if line.startswith("Frames:")).split()[1])
scene = bpy.context.scene
frames = scene.frame_end - scene.frame_start + 1
if frames != declared:
    print("BVH-IMPORT-FAILED frames", frames, "declared", declared)
    sys.exit(1)
print(f"BVH-IMPORT-OK bones={len(armatures[0].data.bones)} frames={frames}")
