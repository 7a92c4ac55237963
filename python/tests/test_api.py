"""The Python API against the CLI's outputs for the same inputs, on ../shared/corpus files."""

import warnings

import numpy as np
import pytest

import mmm
from conftest import read_csv

KIT_LEGACY = "mmm/legacy_kitml/00001_mmm.xml"
PIG_WALK = "c3d/pig/PiG_Motion-FlatFoot-Full.c3d"
CUT = "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml"


def test_read_equals_cli_angles(corpus, cli, tmp_path):
    path = corpus / KIT_LEGACY
    cli("convert", path, "-o", tmp_path / "a.csv", "--csv", "angles")
    header, table = read_csv(tmp_path / "a.csv")
    motion = mmm.read(path).motions[0]
    assert motion.kind == "human" and motion.height_m > 1.0
    assert header[7:] == motion.joint_names
    np.testing.assert_array_equal(motion.timesteps, table[:, 0])
    np.testing.assert_array_equal(motion.root_position, table[:, 1:4])
    np.testing.assert_array_equal(motion.root_rotation, table[:, 4:7])
    np.testing.assert_array_equal(motion.joint_angles, table[:, 7:])
    assert motion.joint_angles.dtype == np.float64
    # Made once, then shared read-only: a getter in a loop copies nothing.
    assert motion.joint_angles is motion.joint_angles
    with pytest.raises(ValueError, match="read-only"):
        motion.joint_angles[0, 0] = 1.0


def fk_table(cli, path, kind, out):
    cli("convert", path, "-o", out, "--csv", kind)
    header, table = read_csv(out)
    names = [h[:-2] for h in header[1::3]]
    return names, table[:, 1:].reshape(len(table), len(names), 3)


@pytest.mark.parametrize("kind", ["joint-positions", "virtual-markers"])
def test_fk_equals_cli(corpus, cli, tmp_path, kind):
    path = corpus / KIT_LEGACY
    names, expected = fk_table(cli, path, kind, tmp_path / "fk.csv")
    motion = mmm.read(path).motions[0]
    compute = mmm.joint_positions if kind == "joint-positions" else mmm.virtual_markers
    got, got_names = compute(motion, return_names=True)
    assert got_names == names
    np.testing.assert_array_equal(compute(motion), got)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-9)
    # Physical sense: the model stands upright, head above the feet.
    assert np.nanmean(got[:, :, 2]) > 0


def test_markers_equal_cli(corpus, cli, tmp_path):
    path = corpus / CUT
    file = mmm.read(path)
    motion = next(m for m in file.motions if m.marker_names)
    cli("convert", path, "-o", tmp_path / "m.csv", "--csv", "markers", "--motion", motion.name)
    header, table = read_csv(tmp_path / "m.csv")
    assert [h[:-2] for h in header[1::3]] == motion.marker_names
    np.testing.assert_array_equal(motion.marker_timesteps, table[:, 0])
    np.testing.assert_array_equal(motion.markers.reshape(len(table), -1), table[:, 1:])


def test_write_equals_cli_and_reads_back(corpus, cli, tmp_path):
    path = corpus / KIT_LEGACY
    cli("convert", path, "-o", tmp_path / "cli.xml")
    file = mmm.read(path)
    mmm.write(file, tmp_path / "py.xml")
    assert (tmp_path / "py.xml").read_bytes() == (tmp_path / "cli.xml").read_bytes()
    mmm.write(file, tmp_path / "legacy.xml", legacy=True)
    again = mmm.read(tmp_path / "legacy.xml")
    assert again.format == "mmm-legacy"
    np.testing.assert_array_equal(again.motions[0].joint_angles, file.motions[0].joint_angles)


def test_motion_from_arrays_round_trips(tmp_path):
    t = np.arange(5) / 100.0
    root = np.column_stack([np.zeros(5), 10.0 * np.arange(5), np.full(5, 950.0)])
    angles = np.linspace(0, 0.5, 10).reshape(5, 2)
    markers = np.full((5, 1, 3), 1.5)
    markers[2] = np.nan
    motion = mmm.Motion(
        "walker", t, root_position=root, root_rotation=np.zeros((5, 3)),
        joint_names=["LKx_joint", "RKx_joint"], joint_angles=angles,
        marker_names=["LHEE"], markers=markers, height_m=1.8, mass_kg=75.0,
    )
    mmm.write(mmm.MotionFile([motion]), tmp_path / "m.xml")
    back = mmm.read(tmp_path / "m.xml").motion("walker")
    assert back.kind == "human" and back.height_m == 1.8 and back.mass_kg == 75.0
    np.testing.assert_array_equal(back.timesteps, t)
    np.testing.assert_array_equal(back.root_position, root)
    np.testing.assert_array_equal(back.joint_angles, angles)
    np.testing.assert_array_equal(back.markers, markers)
    with pytest.raises(mmm.Error, match="joint_angles"):
        mmm.Motion("bad", t, joint_names=["a"], joint_angles=angles)


def test_read_capture_equals_cli(corpus, cli, tmp_path):
    path = corpus / PIG_WALK
    cli("convert", path, "-o", tmp_path / "c.csv", "--csv", "markers")
    header, table = read_csv(tmp_path / "c.csv")
    capture = mmm.read_capture(path)
    assert capture.format == "c3d" and capture.rate_hz == 100.0 and capture.units == "mm"
    assert [h[:-2] for h in header[2::3]] == capture.labels
    np.testing.assert_array_equal(capture.times, table[:, 1])
    # The CLI prints C3D floats as the shortest f32 text: the same float32 values.
    expected = table[:, 2:].astype(np.float32).astype(np.float64)
    np.testing.assert_array_equal(capture.points.reshape(len(table), -1), expected)
    assert capture.points.dtype == np.float64
    # Upright: the head markers above the heel markers.
    head = capture.labels.index("LFHD")
    heel = capture.labels.index("LHEE")
    assert np.nanmean(capture.points[:, head, 2] - capture.points[:, heel, 2]) > 1000
    assert capture.analog.shape[1] == len(capture.analog_labels)


def test_capture_warnings_have_their_kind(corpus):
    path = corpus / "bvh/pybvh__cmu_12_01_walk.bvh"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        capture = mmm.read_capture(path)
    kinds = [w.category.kind for w in caught if issubclass(w.category, mmm.MmmWarning)]
    assert "guessed" in kinds
    assert issubclass(mmm.GuessedWarning, mmm.MmmWarning)
    assert capture.points.shape[0] > 0


@pytest.fixture(scope="module")
def pig_fit(corpus, cli, tmp_path_factory):
    """The Plug-in Gait walk fitted by the CLI and from Python."""
    tmp = tmp_path_factory.mktemp("fit")
    cli("convert", corpus / PIG_WALK, "-o", tmp / "cli.xml", "--report", tmp / "cli.json")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mmm.MmmWarning)
        file, report = mmm.fit(mmm.read_capture(corpus / PIG_WALK), marker_set="auto")
    mmm.write(file, tmp / "py.xml")
    return tmp, file, report


def test_fit_equals_cli(pig_fit):
    tmp, file, report = pig_fit
    cli_motion = mmm.read(tmp / "cli.xml").motions[0]
    motion = file.motions[0]
    assert report["marker_set"] == "plug-in-gait" and report["rms_mm_mean"] < 25
    np.testing.assert_allclose(motion.joint_angles, cli_motion.joint_angles, rtol=0, atol=1e-12)
    np.testing.assert_allclose(motion.root_position, cli_motion.root_position, atol=1e-9)
    assert (tmp / "py.xml").read_bytes() == (tmp / "cli.xml").read_bytes()


def test_fit_marker_set_default_is_kit(corpus):
    """The default set is KIT's; a Plug-in Gait capture names it or says "auto"."""
    capture = mmm.read_capture(corpus / PIG_WALK)
    with pytest.warns(mmm.ContradictedWarning, match="plug-in-gait"):
        _, report = mmm.fit(capture)
    assert report["marker_set"] == "kit"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mmm.MmmWarning)
        _, named = mmm.fit(capture, marker_set="plug-in-gait", height=1.8)
        _, auto = mmm.fit(capture, marker_set=None, height=1.8)
    assert named["marker_set"] == auto["marker_set"] == "plug-in-gait"
    assert named["rms_mm_mean"] == auto["rms_mm_mean"]
    # A KIT subject fits with the default, and nothing is said.
    kit_subject = mmm.read(corpus / CUT).motion("true_1723")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _, report = mmm.fit(kit_subject)
    assert not [w for w in caught if issubclass(w.category, mmm.ContradictedWarning)]
    assert report["marker_set"] == "kit" and report["rms_mm_mean"] < 50  # 37.5 mm uncalibrated


def test_fit_calibrated_on_a_static_trial_file_equals_cli(corpus, cli, tmp_path):
    static = corpus / "c3d/pig/PiG_Calibration-FlatFoot-Full.c3d"
    flags = ["--marker-set", "plug-in-gait", "--calibrate", static]
    cli("convert", corpus / PIG_WALK, "-o", tmp_path / "cli.xml", *flags)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mmm.MmmWarning)
        file, report = mmm.fit(
            mmm.read_capture(corpus / PIG_WALK), marker_set="plug-in-gait", calibrate=static
        )
    assert report["calibrated"] is True and report["rms_mm_mean"] <= 20
    mmm.write(file, tmp_path / "py.xml")
    assert (tmp_path / "py.xml").read_bytes() == (tmp_path / "cli.xml").read_bytes()
    capture = mmm.read_capture(corpus / PIG_WALK)
    with pytest.raises(mmm.ReadError, match="missing.c3d"):
        mmm.fit(capture, marker_set="plug-in-gait", calibrate=tmp_path / "missing.c3d")
    with pytest.raises(mmm.FitError, match="no MoCapMarker data to calibrate on"):
        mmm.fit(capture, marker_set="plug-in-gait", calibrate=str(corpus / KIT_LEGACY))


def test_retarget_equals_cli(pig_fit, cli):
    tmp, file, _ = pig_fit
    cli("retarget", tmp / "cli.xml", "--robot", "g1", "-o", tmp / "g1_cli.xml")
    cli("retarget", tmp / "cli.xml", "--robot", "g1", "-o", tmp / "g1_cli.csv")
    robot = mmm.Robot("g1")
    robot_motion, report = mmm.retarget(file.motions[0], robot)
    mmm.write(robot_motion.to_motion_file(), tmp / "g1_py.xml")
    robot_motion.write_csv(tmp / "g1_py.csv")
    assert (tmp / "g1_py.xml").read_bytes() == (tmp / "g1_cli.xml").read_bytes()
    assert (tmp / "g1_py.csv").read_bytes() == (tmp / "g1_cli.csv").read_bytes()
    assert robot_motion.joint_positions.shape == (len(robot_motion.timesteps), robot.dof)
    assert "tcp_error_mm" in str(report) or report
    # Feet on the floor: the base stays above it.
    assert np.all(robot_motion.base_position[:, 2] > 0)


def test_npz_equals_cli(pig_fit, cli):
    tmp, file, _ = pig_fit
    cli("retarget", tmp / "cli.xml", "--robot", "g1", "-o", tmp / "g1_cli.npz")
    robot_motion, _ = mmm.retarget(file.motions[0], mmm.Robot("g1"))
    robot_motion.to_npz(tmp / "g1_py.npz")
    assert (tmp / "g1_py.npz").read_bytes() == (tmp / "g1_cli.npz").read_bytes()
    ours, tracking = np.load(tmp / "g1_py.npz"), robot_motion.tracking()
    for name in ("joint_pos", "body_pos_w", "body_quat_w"):
        np.testing.assert_array_equal(ours[name], tracking[name].astype(np.float32), err_msg=name)
    # The pelvis stays above the floor, its quaternions are unit.
    assert np.all(ours["body_pos_w"][:, 0, 2] > 0.3)
    np.testing.assert_allclose(np.linalg.norm(ours["body_quat_w"], axis=-1), 1, atol=1e-6)


def test_robot_fk_batch_matches_fk():
    robot = mmm.Robot("g1")
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    assert robot.limits.shape == (robot.dof, 2) and np.all(lo <= hi)
    rng = np.random.default_rng(7)
    q = rng.uniform(np.maximum(lo, -1), np.minimum(hi, 1), size=(4, robot.dof))
    batch = robot.fk_batch(q)
    assert batch.shape == (4, len(robot.link_names), 4, 4)
    for k in range(4):
        poses = robot.fk(q[k])
        for i, link in enumerate(robot.link_names):
            p, rotation = poses[link]
            np.testing.assert_array_equal(batch[k, i, :3, 3], p)
            np.testing.assert_array_equal(batch[k, i, :3, :3], rotation)
    out = np.empty_like(batch)
    assert robot.fk_batch(q, out=out) is out
    np.testing.assert_array_equal(out, batch)
    with pytest.raises(mmm.Error, match="DoF"):
        robot.fk(np.zeros(robot.dof + 1))
    with pytest.raises(mmm.Error, match="out"):
        robot.fk_batch(q, out=np.empty((3, 1, 4, 4)))
    # A subset of links, in the order asked for.
    hands = [robot.link_names[-1], robot.link_names[0]]
    np.testing.assert_array_equal(robot.fk_batch(q, links=hands), batch[:, [-1, 0]])
    assert robot.fk_batch(q, links=[]).shape == (4, 0, 4, 4)
    with pytest.raises(mmm.Error, match="no link 'nose'"):
        robot.fk_batch(q, links=["nose"])


def test_fk_batch_of_a_robot_without_joints(tmp_path):
    """A post: two links, one fixed joint, no DoF (Q has no columns)."""
    (tmp_path / "post.urdf").write_text(
        '<robot name="post"><link name="base"/><link name="top"/>'
        '<joint name="j" type="fixed"><parent link="base"/><child link="top"/>'
        '<origin xyz="0 0 1"/></joint></robot>'
    )
    robot = mmm.Robot(str(tmp_path / "post.urdf"))
    assert robot.dof == 0 and robot.link_names == ["base", "top"]
    poses = robot.fk_batch(np.zeros((600, 0)))
    assert poses.shape == (600, 2, 4, 4)
    np.testing.assert_array_equal(poses[:, 1, :3, 3], np.tile([0.0, 0.0, 1.0], (600, 1)))


def test_handover_database(corpus, tmp_path):
    kth = corpus / "handover/kth_stl_handovers"
    train = sorted((kth / "learning_data").glob("*.csv"))[:20]
    clips = [(p.stem, mmm.read_capture(p).to_motion_file()) for p in train]
    db = mmm.handover.Database.build(clips, "giver", "taker")
    db.save(tmp_path / "kth.mmmdb")
    db = mmm.handover.Database.load(tmp_path / "kth.mmmdb")
    assert db.roles == ("giver", "taker") and db.frames > 0
    observed = sorted((kth / "validation_data").glob("*.csv"))[0]
    receiver, report = db.synthesize(mmm.read_capture(observed).to_motion_file())
    assert receiver.motions and isinstance(report, dict)
