"""pept objects in and out, without pept: stand-ins shaped like pept.LineData / PointData.

pept's classes keep their data in ``.lines`` / ``.points`` (an (n, M) float array) and the
column names in ``.columns``; that is all peptflow reads. ``to_pept()`` is tested against a
stand-in ``pept`` module put into sys.modules, and its error without pept.
"""
import sys
import types

import numpy as np
import pytest

import peptflow

LINE_COLUMNS = ["t", "x1", "y1", "z1", "x2", "y2", "z2"]


class LineData:
    """Shaped like pept.LineData: lines (n, M), columns (M names), sample_size kept."""

    def __init__(self, lines, sample_size=None, overlap=None, columns=LINE_COLUMNS):
        self.lines = np.asarray(lines, dtype=float, order="C")
        self.columns = list(columns)
        self.sample_size, self.overlap = sample_size, overlap


class PointData:
    """Shaped like pept.PointData: points (n, M), columns."""

    def __init__(self, points, sample_size=None, overlap=None, columns=("t", "x", "y", "z")):
        self.points = np.asarray(points, dtype=float, order="C")
        self.columns = list(columns)
        self.sample_size, self.overlap = sample_size, overlap


def lines_through(point, n=400, t0=0.0):
    """n LoRs from face z = 0 to face z = 600 that all pass through `point` (mm)."""
    p = np.asarray(point, dtype=float)
    i = np.arange(n)
    a = np.stack([100.0 + (i % 20) * 20.0, 50.0 + (i // 20) * 20.0, np.zeros(n)], axis=1)
    # The line from a through p, continued to z = 600.
    b = a + (p - a) * (600.0 / p[2])
    return np.column_stack([t0 + i * 0.05, a, b])


def test_linedata_reconstructs_like_its_array():
    lines = lines_through((300.0, 250.0, 300.0))
    got = peptflow.reconstruct(LineData(lines), sample_size=200)
    ref = peptflow.reconstruct(lines, sample_size=200)
    assert len(got) == 2  # 400 LoRs in samples of 200
    np.testing.assert_array_equal(got.data, ref.data)
    # Every line passes exactly through the point: the fit finds it to rounding.
    np.testing.assert_allclose(got.data[:, 1:4], [[300, 250, 300]] * 2, atol=1e-6)


def test_linedata_columns_found_by_name_extras_carried():
    lines = lines_through((280.0, 240.0, 310.0), n=200)
    tof = np.linspace(-1, 1, 200)
    shuffled = ["x2", "t", "tof", "x1", "y1", "z1", "y2", "z2"]
    cols = {c: lines[:, LINE_COLUMNS.index(c)] for c in LINE_COLUMNS}
    cols["tof"] = tof
    obj = LineData(np.column_stack([cols[c] for c in shuffled]), columns=shuffled)
    table = peptflow.from_pept(obj)
    assert table.kind == "lors"
    assert table.columns == LINE_COLUMNS + ["tof"]
    np.testing.assert_array_equal(table.data, lines)
    np.testing.assert_array_equal(table["tof"], tof)
    loc = peptflow.reconstruct(obj, sample_size=200)
    np.testing.assert_allclose(loc.data[0, 1:4], [280, 240, 310], atol=1e-6)


def test_linedata_of_exact_layout_is_not_copied():
    lines = lines_through((300.0, 250.0, 300.0))
    table = peptflow.Table.from_pept(LineData(lines))
    assert table.data is not None and np.shares_memory(table.data, lines)


def test_pointdata_without_error_and_n_used_tracks():
    # A tracer moving along x at 0.5 m/s (= 0.5 mm/ms), one location per ms, as pept's
    # Birmingham method leaves it (t, x, y, z, error) plus a pept label column.
    t = np.arange(200, dtype=float)
    pts = np.column_stack([t, 100 + 0.5 * t, np.full(200, 250.0), np.full(200, 300.0),
                           np.full(200, 0.8), np.zeros(200)])
    obj = PointData(pts, columns=["t", "x", "y", "z", "error", "label"])
    table = peptflow.from_pept(obj)
    assert table.columns == list(peptflow.LOCATION_COLUMNS) + ["label"]
    np.testing.assert_array_equal(table["n_used"], 0.0)  # unknown, as from pept's files
    tracks = peptflow.track(obj, expected_tracers=1)
    inner = slice(10, -10)  # away from the ends, where the fit window is one-sided
    np.testing.assert_allclose(tracks["vx"][inner], 0.5, atol=1e-9)
    np.testing.assert_allclose(tracks["vy"][inner], 0.0, atol=1e-9)
    assert "label" in tracks.columns and "tracer" in tracks.columns

    bare = peptflow.from_pept(PointData(pts[:, :4]))
    np.testing.assert_array_equal(bare["error"], 0.0)


def test_missing_or_mismatched_columns_are_named():
    with pytest.raises(ValueError, match="no column 'z2'"):
        peptflow.from_pept(LineData(np.zeros((3, 6)), columns=LINE_COLUMNS[:6]))
    with pytest.raises(ValueError, match="4 columns but 3 names"):
        peptflow.from_pept(PointData(np.zeros((3, 4)), columns=["t", "x", "y"]))
    with pytest.raises(ValueError, match="expected LoRs"):
        peptflow.reconstruct(PointData(np.zeros((3, 4))))
    with pytest.raises(TypeError, match=r"\.lines or \.points"):
        peptflow.from_pept(object())


def test_tables_are_shaped_like_pept_and_round_trip():
    lors = peptflow.simulate(["static position=300,250,300"], max_lors=1000)
    assert lors.lines.shape == (1000, 8) and lors.columns[-1] == "origin"
    np.testing.assert_array_equal(lors.lines[:, :7], lors.data)
    np.testing.assert_array_equal(lors.lines[:, 7], lors["origin"])
    back = peptflow.from_pept(lors)  # a Table is itself shaped like a LineData
    np.testing.assert_array_equal(back.data, lors.data)
    np.testing.assert_array_equal(back["origin"], lors["origin"])
    loc = peptflow.reconstruct(lors, sample_size=200)
    assert loc.points is loc.data  # no extras: the core block itself
    with pytest.raises(AttributeError, match="has .points"):
        loc.lines  # noqa: B018


def test_to_pept_with_a_stand_in_pept(monkeypatch):
    fake = types.ModuleType("pept")
    fake.LineData, fake.PointData = LineData, PointData
    monkeypatch.setitem(sys.modules, "pept", fake)
    lors = peptflow.simulate(["static position=300,250,300"], max_lors=400)
    ld = lors.to_pept(sample_size=200)
    assert isinstance(ld, LineData) and ld.sample_size == 200
    assert ld.columns == lors.columns
    np.testing.assert_array_equal(ld.lines, lors.lines)
    loc = peptflow.reconstruct(ld, sample_size=200)
    pd = loc.to_pept()
    assert isinstance(pd, PointData) and pd.columns == list(peptflow.LOCATION_COLUMNS)
    # The static tracer: both samples within a few mm (sigma 4 mm blur / sqrt(100 lines)).
    np.testing.assert_allclose(pd.points[:, 1:4], [[300, 250, 300]] * len(pd.points), atol=5)


def test_to_pept_without_pept_says_what_to_do(monkeypatch):
    monkeypatch.setitem(sys.modules, "pept", None)  # import pept raises ImportError
    table = peptflow.reconstruct(lines_through((300.0, 250.0, 300.0)), sample_size=200)
    with pytest.raises(ImportError, match=r"needs pept.*\.points"):
        table.to_pept()


def test_write_csv_takes_pept_objects(scratch):
    lines = lines_through((300.0, 250.0, 300.0), n=50)
    path = scratch / "lors.csv"
    peptflow.write_csv(LineData(lines), path, dialect="pept")
    np.testing.assert_array_equal(peptflow.read_lors(path).data, lines)
