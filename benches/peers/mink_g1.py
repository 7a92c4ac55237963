#!/usr/bin/env python3
"""Peer benchmark: differential IK with PyPI `mink` on the G1 MJCF, on the targets we retarget to.

GMR (YanjieZe/GMR) retargets with mink `FrameTask`s solved by daqp with damping 0.5, several IK
steps per frame until the error stops falling; this script does the same on one set of targets
and scores mink's joint motion and ours with one evaluator (MuJoCo's own forward kinematics):

  targets  the pelvis pose of our output (both solvers get the same base), and each hand and
           foot relative to its anchor, as our profile defines them (robots/models/g1_mjcf/
           profile.toml): wrist yaw body from the shoulder pitch body, ankle roll body from the hip
           pitch body, to follow the human's wrist from its shoulder and ankle from its hip
           (`mmm convert --csv joint-positions`), scaled by the limb's length ratio (robot zero
           pose / longest human limb over the motion). mink gets them as RelativeFrameTasks.
  errors   |(robot point − robot anchor) − target|, world frame, mm, over the four points.
           mink minimises only this (plus a weak posture term); our retargeter also keeps the
           joint angles similar to the human's, so this metric favours mink.
  skate    mean horizontal speed (mm/s) of each robot foot over the frames where the human foot
           is planted: its ankle within 30 mm of its lowest height in the motion and slower than
           0.25 m/s horizontally. The same frames for both solvers.
  limits   frame·joint pairs outside the MJCF joint ranges (1e-6 rad slack).
  speed    frames/s of mink's solve loop (wall clock, one process, one thread).

Usage (needs `mujoco`, `mink`, `numpy` from PyPI; see benches/peers/mink_g1.sh for the whole run):
  mink_g1.py MODEL_STRIPPED.xml HUMAN_ANGLES.csv HUMAN_JOINTS.csv OURS_ANGLES.csv OUT.json
"""
import csv
import importlib.metadata
import json
import sys
import time

import mink
import mujoco
import numpy as np

POINTS = {  # robot body: its anchor body, the robot and human joints of the limb (the G1 MJCF profile)
    "left_wrist_yaw_link": ("left_shoulder_pitch_link", "left_elbow_link", "LWy_joint", "LEx_joint", "LSx_joint"),
    "right_wrist_yaw_link": ("right_shoulder_pitch_link", "right_elbow_link", "RWy_joint", "REx_joint", "RSx_joint"),
    "left_ankle_roll_link": ("left_hip_pitch_link", "left_knee_link", "LAx_joint", "LKx_joint", "LHx_joint"),
    "right_ankle_roll_link": ("right_hip_pitch_link", "right_knee_link", "RAx_joint", "RKx_joint", "RHx_joint"),
}
FEET = ("left_ankle_roll_link", "right_ankle_roll_link")
PLANTED_HEIGHT_M = 0.030
PLANTED_SPEED_M_S = 0.25


def read_table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array(rows[1:], dtype=float)
    return {name: values[:, i] for i, name in enumerate(header)}


def rpy_quat_wxyz(roll, pitch, yaw):
    """Quaternion of R = Rz(yaw)·Ry(pitch)·Rx(roll), the MMM RootRotation convention."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.array([
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ])


def joint_names(model):
    return [model.joint(j).name for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]


def qpos_of(model, table):
    """MuJoCo qpos per frame from an angles CSV of ours (root mm + rpy rad, joints rad)."""
    frames = len(table["time"])
    qpos = np.tile(model.qpos0, (frames, 1))
    qpos[:, 0:3] = np.stack([table["root_x"], table["root_y"], table["root_z"]], 1) / 1000.0
    for f in range(frames):
        qpos[f, 3:7] = rpy_quat_wxyz(table["root_roll"][f], table["root_pitch"][f], table["root_yaw"][f])
    for j in range(model.njnt):
        name = model.joint(j).name
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and name in table:
            qpos[:, model.jnt_qposadr[j]] = table[name]
    return qpos


def node_path(joints, node):
    return np.stack([joints[f"{node}_{a}"] for a in "xyz"], 1) / 1000.0


def world_positions(model, qpos, bodies):
    data = mujoco.MjData(model)
    paths = {b: np.zeros((len(qpos), 3)) for b in bodies}
    for f, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for b in bodies:
            paths[b][f] = data.xpos[model.body(b).id]
    return paths


def relative_targets(model, joints):
    """Per point, the human vector anchor → point (world, m) scaled by the limb's length ratio:
    upper + lower segment, robot (zero pose) over human (median over the motion)."""
    zero = world_positions(model, model.qpos0[None, :], [b for chain in POINTS.values() for b in chain[:2]] + list(POINTS))
    out = {}
    for point, (anchor, middle, node, middle_node, anchor_node) in POINTS.items():
        robot_length = sum(np.linalg.norm(zero[a][0] - zero[b][0]) for a, b in ((anchor, middle), (middle, point)))
        human_length = sum(
            np.median(np.linalg.norm(node_path(joints, a) - node_path(joints, b), axis=1))
            for a, b in ((anchor_node, middle_node), (middle_node, node))
        )
        human = node_path(joints, node) - node_path(joints, anchor_node)
        out[point] = human * robot_length / human_length
    return out


def relative_paths(model, qpos):
    paths = world_positions(model, qpos, {b for p, chain in POINTS.items() for b in (p, chain[0])})
    return paths, {p: paths[p] - paths[chain[0]] for p, chain in POINTS.items()}


def planted(joints, node, dt):
    p = node_path(joints, node)
    speed = np.zeros(len(p))
    speed[1:] = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1) / dt
    return (p[:, 2] < p[:, 2].min() + PLANTED_HEIGHT_M) & (speed < PLANTED_SPEED_M_S)


def score(model, qpos, target, joints, dt):
    paths, relative = relative_paths(model, qpos)
    errors = np.concatenate([np.linalg.norm(relative[p] - target[p], axis=1) for p in POINTS]) * 1000.0
    skate, contact_frames = [], 0
    for foot in FEET:
        mask = planted(joints, POINTS[foot][2], dt)
        v = np.zeros(len(qpos))
        v[1:] = np.linalg.norm(np.diff(paths[foot][:, :2], axis=0), axis=1) / dt * 1000.0
        skate.append(v[mask])
        contact_frames += int(mask.sum())
    violations = 0
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and model.jnt_limited[j]:
            lo, hi = model.jnt_range[j]
            q = qpos[:, model.jnt_qposadr[j]]
            violations += int(np.sum((q < lo - 1e-6) | (q > hi + 1e-6)))
    return {
        "tcp_error_mm_mean": float(errors.mean()),
        "tcp_error_mm_p95": float(np.percentile(errors, 95)),
        "foot_skate_mm_per_s": float(np.concatenate(skate).mean()),
        "contact_frames": contact_frames,
        "limit_violations": violations,
    }


def solve_mink(model, base_qpos, target):
    """GMR's loop: one mink step, then more while the error falls by > 1e-3, at most 10."""
    configuration = mink.Configuration(model)
    pelvis = mink.FrameTask("pelvis", "body", position_cost=100.0, orientation_cost=10.0)
    points = {
        p: mink.RelativeFrameTask(p, "body", anchor, "body", position_cost=10.0, orientation_cost=0.0)
        for p, (anchor, *_) in POINTS.items()
    }
    posture = mink.PostureTask(model, cost=1e-2)
    tasks = [pelvis, posture, *points.values()]
    limits = [mink.ConfigurationLimit(model)]
    configuration.update(base_qpos[0])
    posture.set_target_from_configuration(configuration)
    out = np.zeros_like(base_qpos)
    dt = 0.01

    def aim(f):
        # The targets are world vectors; a RelativeFrameTask wants them in its anchor's frame.
        for p, task in points.items():
            anchor = configuration.get_transform_frame_to_world(POINTS[p][0], "body")
            task.set_target(mink.SE3.from_translation(anchor.rotation().inverse().apply(target[p][f])))

    def error():
        return sum(np.linalg.norm(t.compute_error(configuration)) for t in tasks[2:])

    started = time.perf_counter()
    for f in range(len(base_qpos)):
        pelvis.set_target(mink.SE3(np.concatenate([base_qpos[f, 3:7], base_qpos[f, 0:3]])))
        aim(f)
        current = error()
        for _ in range(10):
            velocity = mink.solve_ik(configuration, tasks, dt, solver="daqp", damping=0.5, limits=limits)
            configuration.integrate_inplace(velocity, dt)
            aim(f)
            following = error()
            if current - following <= 1e-3:
                break
            current = following
        out[f] = configuration.q
    seconds = time.perf_counter() - started
    return out, len(base_qpos) / seconds


def main(model_path, human_angles, human_joints, ours_angles, out_path):
    model = mujoco.MjModel.from_xml_path(model_path)
    human, joints, ours = read_table(human_angles), read_table(human_joints), read_table(ours_angles)
    dt = float(np.median(np.diff(human["time"])))
    ours_qpos = qpos_of(model, ours)
    target = relative_targets(model, joints)
    mink_qpos, mink_fps = solve_mink(model, ours_qpos, target)
    result = {
        "frames": len(ours_qpos),
        "mink": {"version": importlib.metadata.version("mink"), "frames_per_second": mink_fps,
                 **score(model, mink_qpos, target, joints, dt)},
        "ours": score(model, ours_qpos, target, joints, dt),
    }
    with open(out_path, "w") as f:
        json.dump(result, f, indent=1)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    if len(sys.argv) != 6:
        sys.exit(__doc__)
    main(*sys.argv[1:])
