"""pathfollow.import_opendrive: the arrays `pathfollow path import` writes."""

import csv
import subprocess

import numpy as np
import pytest

import pathfollow


def _read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return tuple(np.array([float(r[k]) for r in rows]) for k in ("x", "y", "v_ref"))


def test_the_same_arrays_as_the_cli_bit_for_bit(repo, cli, tmp_path):
    source = repo / "tracks" / "roads" / "sources" / "curves.xodr"
    out = tmp_path / "curves.csv"
    subprocess.run([cli, "path", "import", str(source), "--out", str(out), "--lane", "1", "--from", "375",
                    "--length", "400", "--max-lateral-accel", "2.943", "--speed", "25"], check=True)
    x, y, v_ref = pathfollow.import_opendrive(source, lane=1, start=375, length=400, max_lateral_accel=2.943,
                                              speed=25)
    cx, cy, cv = _read_csv(out)
    assert x.dtype == np.float64 and x.shape == (401,)
    assert np.array_equal(x, cx) and np.array_equal(y, cy) and np.array_equal(v_ref, cv)
    # The speed cap binds in the curves, and never above the asked speed.
    assert v_ref.max() == 25 and v_ref.min() < 20
    # The config's path settings are the defaults: spacing 2 m, no cap.
    x2, y2, v2 = pathfollow.import_opendrive(source, road="1", overrides={"path.waypoint_spacing": 2.0}, speed=25)
    assert np.all(v2 == 25)
    assert np.allclose(np.hypot(np.diff(x2), np.diff(y2)), 2.0, atol=1e-3)
    result = pathfollow.evaluate("mpc", path=(x, y, v_ref))
    assert result.completed == 1


def test_errors_are_one_line_naming_file_line_and_element(repo, tmp_path):
    bad = tmp_path / "bad.xodr"
    bad.write_text('<OpenDRIVE>\n<road id="1">\n<planView>\n<geometry s="0" x="0" y="0" hdg="0" length="10">'
                   "<arc/></geometry>\n</planView></road></OpenDRIVE>\n")
    with pytest.raises(pathfollow.Error, match=r'bad\.xodr:4: <arc>: attribute "curvature" is missing$'):
        pathfollow.import_opendrive(bad)
    with pytest.raises(pathfollow.Error, match='no road with id "7"'):
        pathfollow.import_opendrive(repo / "tracks" / "roads" / "sources" / "curve_r100.xodr", road=7)
    with pytest.raises(pathfollow.Error, match=r"--spacing = 0: must be in \[0\.01, 1000\] m"):
        pathfollow.import_opendrive(repo / "tracks" / "roads" / "sources" / "curve_r100.xodr", spacing=0)
