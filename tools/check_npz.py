#!/usr/bin/env python3
"""Check a motion .npz of `mmm retarget -o X.npz` the way RL trainers use it.

Usage: check_npz.py MOTION.npz [MODEL.xml] [--tolerance 1e-5]

1. numpy loads it without pickles: `fps` float64 (1,); `joint_pos`, `joint_vel` (T, J),
   `body_pos_w`, `body_lin_vel_w`, `body_ang_vel_w` (T, B, 3), `body_quat_w` (T, B, 4) float32;
   `joint_names` (J,) and `body_names` (B,) unicode strings (the BeyondMimic / mjlab layout).
2. With MODEL.xml (a MuJoCo MJCF robot with a free joint): MuJoCo compiles a copy of the model
   without meshes (written beside the model so relative paths resolve, deleted afterwards; every
   geom, mesh, height field, skin and file texture removed, `boundmass`/`boundinertia` set so
   bodies that got their mass from mesh geoms still compile; body frames are unchanged). For every
   frame qpos = the free joint from the root body's `body_pos_w`/`body_quat_w`, the joints from
   `joint_pos` by name; `mj_kinematics` then has to reproduce `body_pos_w` and `body_quat_w`
   (q and -q are one rotation) of every body within the tolerance.

Prints one JSON object; exit 0 when every check passes, 1 otherwise.
"""
import argparse
import json
import os
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

FLOAT_ARRAYS = {
    "joint_pos": ("T", "J"),
    "joint_vel": ("T", "J"),
    "body_pos_w": ("T", "B", 3),
    "body_quat_w": ("T", "B", 4),
    "body_lin_vel_w": ("T", "B", 3),
    "body_ang_vel_w": ("T", "B", 3),
}


def check_layout(data, problems):
    if data["fps"].dtype != np.float64 or data["fps"].shape != (1,):
        problems.append(f"fps: {data['fps'].dtype} {data['fps'].shape}, expected float64 (1,)")
    sizes = {"T": data["joint_pos"].shape[0], "J": len(data["joint_names"]), "B": len(data["body_names"])}
    for name, dims in FLOAT_ARRAYS.items():
        expected = tuple(sizes.get(d, d) for d in dims)
        if data[name].dtype != np.float32 or data[name].shape != expected:
            problems.append(f"{name}: {data[name].dtype} {data[name].shape}, expected float32 {expected}")
        if not np.all(np.isfinite(data[name])):
            problems.append(f"{name}: values that are not finite")
    for name in ("joint_names", "body_names"):
        if data[name].dtype.kind != "U" or data[name].ndim != 1:
            problems.append(f"{name}: {data[name].dtype} {data[name].shape}, expected 1-D unicode")
    norms = np.linalg.norm(data["body_quat_w"], axis=-1)
    if norms.size and np.max(np.abs(norms - 1.0)) > 1e-5:
        problems.append("body_quat_w: quaternions that are not unit")
    return sizes


def stripped_copy(model_path):
    """A mesh-free copy of the model beside it; returns its path."""
    tree = ET.parse(model_path)
    root = tree.getroot()
    for parent in list(root.iter()):
        for child in list(parent):
            if child.tag in ("geom", "mesh", "hfield", "skin") or (child.tag == "texture" and child.get("file")):
                parent.remove(child)
            elif child.tag == "material":
                child.attrib.pop("texture", None)
            elif child.tag in ("contact", "sensor"):
                parent.remove(child)  # contact pairs and sensors may name removed geoms
    compiler = root.find("compiler")
    if compiler is None:
        compiler = ET.Element("compiler")
        root.insert(0, compiler)
    compiler.set("boundmass", compiler.get("boundmass", "1e-6"))
    compiler.set("boundinertia", compiler.get("boundinertia", "1e-9"))
    folder = os.path.dirname(os.path.abspath(model_path))
    handle, path = tempfile.mkstemp(prefix=".check_npz_", suffix=".xml", dir=folder)
    with os.fdopen(handle, "wb") as out:
        tree.write(out)
    return path


def check_kinematics(data, model_path, tolerance, problems):
    import mujoco

    path = stripped_copy(model_path)
    try:
        model = mujoco.MjModel.from_xml_path(path)
    finally:
        os.remove(path)
    mj = mujoco.MjData(model)
    free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    if len(free) != 1:
        problems.append(f"the model has {len(free)} free joints, expected one")
        return {}
    free_adr = model.jnt_qposadr[free[0]]
    root_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.jnt_bodyid[free[0]])
    body_names = [str(n) for n in data["body_names"]]
    if root_name not in body_names:
        problems.append(f"the root body {root_name} is not in body_names")
        return {}
    root = body_names.index(root_name)
    joint_adr = [model.joint(str(n)).qposadr[0] for n in data["joint_names"]]
    body_ids = [model.body(n).id for n in body_names]
    worst_p, worst_q = 0.0, 0.0
    for f in range(data["joint_pos"].shape[0]):
        qpos = model.qpos0.copy()
        qpos[free_adr:free_adr + 3] = data["body_pos_w"][f, root]
        qpos[free_adr + 3:free_adr + 7] = data["body_quat_w"][f, root]
        qpos[joint_adr] = data["joint_pos"][f]
        mj.qpos[:] = qpos
        mujoco.mj_kinematics(model, mj)
        p = mj.xpos[body_ids]
        q = mj.xquat[body_ids]
        ours_p = data["body_pos_w"][f].astype(np.float64)
        ours_q = data["body_quat_w"][f].astype(np.float64)
        worst_p = max(worst_p, float(np.max(np.abs(p - ours_p))))
        dq = np.minimum(np.abs(q - ours_q).max(axis=1), np.abs(q + ours_q).max(axis=1))
        worst_q = max(worst_q, float(np.max(dq)))
    if worst_p > tolerance or worst_q > tolerance:
        problems.append(f"MuJoCo's FK differs: position {worst_p:.3g} m, quaternion {worst_q:.3g}")
    return {"mujoco_version": mujoco.__version__, "max_position_error_m": worst_p, "max_quaternion_error": worst_q}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("npz")
    parser.add_argument("model", nargs="?")
    parser.add_argument("--tolerance", type=float, default=1e-5)
    args = parser.parse_args()
    problems = []
    with np.load(args.npz, allow_pickle=False) as npz:
        data = {k: npz[k] for k in npz.files}
    missing = [k for k in ["fps", "joint_names", "body_names", *FLOAT_ARRAYS] if k not in data]
    if missing:
        print(json.dumps({"ok": False, "problems": [f"missing arrays: {missing}"]}))
        return 1
    sizes = check_layout(data, problems)
    report = {"frames": int(sizes["T"]), "joints": int(sizes["J"]), "bodies": int(sizes["B"]),
              "fps": float(data["fps"][0]), "numpy_version": np.__version__}
    if args.model and not problems:
        report.update(check_kinematics(data, args.model, args.tolerance, problems))
    report["ok"] = not problems
    report["problems"] = problems
    print(json.dumps(report))
    return 0 if not problems else 1


if __name__ == "__main__":
    sys.exit(main())
