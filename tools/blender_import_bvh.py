"""Import a BVH with Blender's own importer, headless, and check the armature and frame count.

    blender -b --factory-startup --python tools/blender_import_bvh.py -- FILE.bvh [JOINTS.csv]

Prints `BVH-IMPORT-OK bones=N frames=F` and exits 0, or exits 1. With JOINTS.csv (what
`mmm convert FILE.bvh -o JOINTS.csv --bvh-unit m` writes: joint positions in mm, MMM frame), the
head of every bone in Blender's world is compared with it at the first, middle and last frame
(Blender's default import turns Y-up BVH into its Z-up world: MMM (x, y, z) is (-x, -y, z) there)
and the largest difference is printed as `max_error_mm=`; over 0.5 mm fails. Blender 3.4 (Debian bookworm)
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
armature = armatures[0]
start, end = armature.animation_data.action.frame_range
frames = int(round(end - start)) + 1
if frames != declared:
    print("BVH-IMPORT-FAILED frames", frames, "declared", declared)
    sys.exit(1)

worst = 0.0
args = sys.argv[sys.argv.index("--") + 1 :]
if len(args) > 1:
    with _open(args[1]) as f:
        rows = [line.rstrip("\n").split(",") for line in f]
    header = rows[0]
    scene = bpy.context.scene
    for index in sorted({0, (frames - 1) // 2, frames - 1}):
        scene.frame_set(int(start) + index)
        row = rows[1 + index]
        for bone in armature.pose.bones:
            column = header.index(bone.name + "_x")
            x, y, z = (float(v) for v in row[column : column + 3])
            head = armature.matrix_world @ bone.head
            expected = (-x / 1000.0, -y / 1000.0, z / 1000.0)
            error = max(abs(a - b) for a, b in zip(head, expected)) * 1000.0
            worst = max(worst, error)
    if worst > 0.5:
        print(f"BVH-IMPORT-FAILED max_error_mm={worst}")
        sys.exit(1)
print(f"BVH-IMPORT-OK bones={len(armature.data.bones)} frames={frames} max_error_mm={worst:.6f}")
