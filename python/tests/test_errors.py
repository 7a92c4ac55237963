"""Bad inputs raise the typed exceptions with the CLI's messages; fuzz inputs never crash."""

import pathlib

import pytest

import mmm

REPO = pathlib.Path(__file__).resolve().parents[2]


def cli_error(cli, *args):
    out = cli(*args, check=False)
    assert out.returncode == 1, out.stderr
    return out.stderr.strip().splitlines()[-1].removeprefix("error: ")


def test_missing_file_is_a_read_error(cli, tmp_path):
    missing = tmp_path / "missing.xml"
    with pytest.raises(mmm.ReadError) as raised:
        mmm.read(missing)
    assert str(raised.value) == cli_error(cli, "info", missing)


def test_malformed_xml_is_a_format_error(cli, tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text('<MMM version="2.0"><Motion name="m"><Sensors><Sensor type="Kinematic">')
    with pytest.raises(mmm.FormatError) as raised:
        mmm.read(bad)
    assert isinstance(raised.value, mmm.ReadError) and isinstance(raised.value, mmm.Error)
    assert str(raised.value) == cli_error(cli, "convert", bad, "-o", tmp_path / "out.xml")


def test_bad_capture_is_a_format_error(cli, tmp_path):
    bad = tmp_path / "bad.c3d"
    bad.write_bytes(b"\x02\x50" + b"\x00" * 30)
    with pytest.raises(mmm.FormatError) as raised:
        mmm.read_capture(bad)
    assert str(raised.value) == cli_error(cli, "convert", bad, "-o", tmp_path / "out.csv",
                                          "--csv", "markers")


def test_unknown_robot_is_a_robot_error(cli, corpus, tmp_path):
    with pytest.raises(mmm.RobotError) as raised:
        mmm.Robot("no-such-robot")
    message = cli_error(cli, "retarget", corpus / "mmm/legacy_kitml/00001_mmm.xml",
                        "--robot", "no-such-robot", "-o", tmp_path / "out.xml")
    assert str(raised.value) == message


def test_failed_write_leaves_no_file(tmp_path):
    motion = mmm.Motion("m", [0.0, 0.1], root_position=[[0, 0, 0], [0, 0, 1.0]])
    target = tmp_path / "no-such-dir" / "out.xml"
    with pytest.raises(mmm.OutputError, match="writing"):
        mmm.write(mmm.MotionFile([motion]), target)
    assert not target.exists()


def truncations(data):
    for n in (0, 1, 16, 255, 512, 600, len(data) // 3, len(data) // 2, len(data) - 1):
        yield data[: max(0, min(n, len(data)))]


@pytest.mark.parametrize("rel", ["mmm/legacy_kitml/00001_mmm.xml", "c3d/pig/PiG_Motion-FlatFoot-Full.c3d"])
def test_truncated_corpus_files_raise_or_read(corpus, tmp_path, rel):
    data = (corpus / rel).read_bytes()
    reader = mmm.read if rel.endswith(".xml") else mmm.read_capture
    for k, part in enumerate(truncations(data)):
        path = tmp_path / f"cut{k}{pathlib.Path(rel).suffix}"
        path.write_bytes(part)
        try:
            with _quiet():
                reader(path)
        except mmm.Error:
            pass


def test_fuzz_seeds_raise_or_load(tmp_path):
    seeds = sorted((REPO / "fuzz" / "seeds").rglob("*"))
    files = [s for s in seeds if s.is_file()]
    assert files, "fuzz/seeds holds the seed inputs"
    for seed in files:
        for reader in (mmm.Robot, mmm.read, mmm.read_capture):
            try:
                with _quiet():
                    reader(str(seed))
            except mmm.Error:
                pass


class _quiet:
    def __enter__(self):
        import warnings

        self._catch = warnings.catch_warnings()
        self._catch.__enter__()
        warnings.simplefilter("ignore")

    def __exit__(self, *exc):
        return self._catch.__exit__(*exc)
