"""The Python package `mmm` against the Python tools people use instead (figures in BENCHMARKS.md).

- `mmm.read_capture` (points and analog as float64 numpy arrays) vs `ezc3d.c3d(path)` and vs
  py-c3d (`c3d.Reader`, every frame's points and analog stacked into numpy arrays), on the six C3D
  files of the C3D reading table;
- `mmm.read` of a large MMM file plus its arrays (every motion's timesteps, root pose, joint angles
  and markers) vs the pure-Python `xml.etree` reader of `etree_parse.py` on the same file;
- `Robot.fk_batch` (all links into a new array, into `out=`, four end effectors with `links=`) vs
  pinocchio's Python FK per configuration (`forwardKinematics` + `updateFramePlacements` in a
  loop, and that loop copying the poses into the same array) on the G1 URDF; `np.ones` of the
  output's shape as the floor of any new array.

Best of N wall times, same process. Usage (a release build of the package in the venv:
`pip install ./python`):

    python benches/python/bench_python.py [../shared] [repeats]
"""

import pathlib
import re
import sys
import time
import warnings

import numpy as np

import mmm

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))
import etree_parse  # noqa: E402

C3D_FILES = [
    "c3d.org/sample_00/Advanced_Realtime_Tracking_GmbH/arthuman-sample.c3d",
    "c3d.org/sample_00/Cometa_Systems/EMG_Data_Cometa.c3d",
    "c3d.org/sample_34/AlbertoREAL.c3d",
    "c3d.org/sample_34/AlbertoINT.c3d",
    "c3d.org/sample_00/Codamotion/codamotion_gaitwands_20150204.c3d",
    "pig/PiG_Motion-FlatFoot-Full.c3d",
]
MMM_SOURCE = "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml"
LARGE_BYTES = 50 << 20


def best(f, repeats):
    """The best wall time of `repeats` calls; freeing the result is not timed."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = f()
        times.append(time.perf_counter() - t0)
        del result
    return min(times)


def ours_capture(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c = mmm.read_capture(path)
    return c.points, c.analog


def ezc3d_capture(path):
    import ezc3d

    c = ezc3d.c3d(str(path))
    return c["data"]["points"], c["data"]["analogs"]


def pyc3d_capture(path):
    import c3d

    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = c3d.Reader(f)
        points, analog = [], []
        for _, p, a in reader.read_frames():
            points.append(p[:, :3])
            if a.ndim == 2 and a.size:
                analog.append(a)
    return np.stack(points), np.concatenate(analog, axis=1) if analog else None


def large_mmm(shared, path):
    """The Cut file's motions repeated (renamed) until the document is ≥ 50 MB."""
    if path.exists():
        return path
    text = (shared / "corpus" / MMM_SOURCE).read_text()
    start, end = text.index("<Motion "), text.rindex("</Motion>") + len("</Motion>")
    motions = text[start:end]
    copies = -(-LARGE_BYTES // len(text))
    body = "\n".join(
        re.sub(r'(<Motion [^>]*name=")([^"]*)"', rf'\1\2_{c}"', motions) for c in range(copies)
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text[:start] + body + text[end:])
    return path


def ours_mmm(path):
    arrays = []
    for m in mmm.read(path).motions:
        arrays += [m.timesteps, m.root_position, m.root_rotation, m.joint_angles, m.markers]
    return arrays


def etree_arrays(path):
    """`etree_parse.parse`, then each sensor's rows as one float64 numpy array: the same arrays."""
    motions, _ = etree_parse.parse(path)
    return [
        [(kind, np.array(rows, dtype=np.float64)) for kind, rows in sensors]
        for _, sensors in motions
    ]


def pin_fk(urdf, q, links):
    """pinocchio per configuration: FK only, and FK plus the (T, L, 4, 4) link poses."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frames = [model.getFrameId(name, pin.BODY) for name in links]

    def run():
        for row in q:
            pin.forwardKinematics(model, data, row)
            pin.updateFramePlacements(model, data)

    def arrays():
        out = np.empty((len(q), len(frames), 4, 4))
        for k, row in enumerate(q):
            pin.forwardKinematics(model, data, row)
            pin.updateFramePlacements(model, data)
            out[k] = [data.oMf[f].homogeneous for f in frames]
        return out

    return model, run, arrays


def main():
    shared = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else REPO.parent / "shared"
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    print("| file | size | mmm.read_capture | ezc3d | py-c3d | ÷ ezc3d | ÷ py-c3d |")
    print("|---|---|---|---|---|---|---|")
    for rel in C3D_FILES:
        path = shared / "corpus" / "c3d" / rel
        mb = path.stat().st_size / 1e6
        ours = best(lambda: ours_capture(path), repeats)
        ez = best(lambda: ezc3d_capture(path), repeats)
        try:
            py = best(lambda: pyc3d_capture(path), max(1, repeats // 2))
            py_cells = f"{py * 1e3:.0f} ms", f"{py / ours:.0f}×"
        except Exception as e:  # py-c3d refuses some files: say so in the table
            py_cells = f"fails ({type(e).__name__})", "–"
        print(f"| {path.stem} | {mb:.2f} MB | {ours * 1e3:.1f} ms | {ez * 1e3:.1f} ms | "
              f"{py_cells[0]} | {ez / ours:.0f}× | {py_cells[1]} |")

    large = large_mmm(shared, REPO / "target" / "bench-data" / "mmm_large_python.xml")
    mb = large.stat().st_size / 1e6
    ours = best(lambda: ours_mmm(large), repeats)
    etree = best(lambda: etree_arrays(large), max(1, repeats // 2))
    print(f"\n| MMM file {mb:.1f} MB | mmm.read + arrays {ours * 1e3:.0f} ms ({mb / ours:.0f} MB/s) | "
          f"xml.etree + numpy {etree:.2f} s ({mb / etree:.1f} MB/s) | {etree / ours:.0f}× |")

    urdf = REPO / "robots" / "models" / "g1" / "g1_29dof_rev_1_0.urdf"
    robot = mmm.Robot(str(urdf))
    frames = 10_000
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    q = np.random.default_rng(1).uniform(np.maximum(lo, -1), np.minimum(hi, 1), (frames, robot.dof))
    fresh = best(lambda: robot.fk_batch(q), repeats)
    out = robot.fk_batch(q)
    reused = best(lambda: robot.fk_batch(q, out=out), repeats)
    ends = ["left_rubber_hand", "right_rubber_hand", "left_ankle_roll_link", "right_ankle_roll_link"]
    subset = best(lambda: robot.fk_batch(q, links=ends), repeats)
    # The floor of a new array: numpy making and filling one of the same shape (fresh pages).
    floor = best(lambda: np.ones(out.shape), repeats)
    model, run, arrays = pin_fk(urdf, q, robot.link_names)
    assert model.nq == robot.dof, (model.nq, robot.dof)
    pin_t = best(run, repeats)
    pin_arrays = best(arrays, max(1, repeats // 2))
    # Same configuration, same poses (our joint order is pinocchio's for this URDF).
    np.testing.assert_allclose(arrays()[:3], robot.fk_batch(q[:3]), atol=1e-9)
    each = lambda t: f"{t * 1e3:.1f} ms ({t / frames * 1e6:.2f} µs each)"  # noqa: E731
    print(f"\n| G1 FK, {frames} configurations, {robot.dof} DoF, {len(robot.link_names)} links | "
          f"fk_batch(Q) {each(fresh)} | fk_batch(Q, out=) {each(reused)} | "
          f"pinocchio FK loop {each(pin_t)} | pinocchio FK + poses into an array {each(pin_arrays)} |")
    print(f"| | fk_batch(Q, links=4 end effectors) {each(subset)} | np.ones(({frames}, "
          f"{len(robot.link_names)}, 4, 4)) {each(floor)} |")
    print(f"| ratios | pin loop ÷ fk_batch: {pin_t / fresh:.1f}× (new array), "
          f"{pin_t / reused:.1f}× (out=), {pin_t / subset:.1f}× (4 links) | pin with poses ÷ "
          f"fk_batch: {pin_arrays / fresh:.1f}×, {pin_arrays / reused:.1f}× (out=) |")


if __name__ == "__main__":
    main()
