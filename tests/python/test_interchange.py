"""pept interchange (CSV) and ParaView export (VTK XML)."""
import json
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import peptflow


# ---------------------------------------------------------------------------- pept
def pept_savetxt(path, rows, columns):
    """Writes `rows` exactly as pept's LineData/PointData.to_csv does: numpy.savetxt with
    delimiter " ", header " ".join(columns) (so the first line is "# t x1 ..."), fmt "%.18e"."""
    with open(path, "w") as f:
        f.write("# " + " ".join(columns) + "\n")
        for r in rows:
            f.write(" ".join("%.18e" % v for v in r) + "\n")


def pept_read_csv(path):
    """What pept.read_csv returns: pandas.read_csv(sep=r"\\s+", header="infer") as a float
    array. pandas names the columns from the first line; a row with fewer fields than names
    gets NaN in the missing ones. (pandas is not installed here, so this mirrors it.)"""
    with open(path) as f:
        names = f.readline().split()
        rows = []
        for line in f:
            fields = line.split()
            if not fields:
                continue
            fields += ["nan"] * (len(names) - len(fields))
            rows.append([float(v) for v in fields])
    return names, np.array(rows, dtype=float)


def test_reads_pept_line_data(scratch):
    rng = np.random.default_rng(5)
    rows = np.column_stack([np.sort(rng.uniform(0, 100, 50)), rng.uniform(0, 600, (50, 6))])
    path = scratch / "lines.csv"
    pept_savetxt(path, rows, ["t", "x1", "y1", "z1", "x2", "y2", "z2"])
    lors = peptflow.read_lors(path)
    # %.18e keeps 19 significant digits: the doubles come back exactly.
    assert np.array_equal(lors.data, rows)


def test_reads_pept_point_data_with_extra_columns(scratch):
    rng = np.random.default_rng(6)
    n = 40
    rows = np.column_stack([np.arange(n) * 2.0, rng.uniform(0, 500, (n, 3)),
                            rng.uniform(0.5, 2, n), rng.integers(5, 50, n), np.zeros(n)])
    path = scratch / "points.csv"
    pept_savetxt(path, rows, ["t", "x", "y", "z", "error", "cluster_size", "label"])
    loc = peptflow.read_locations(path)
    assert np.array_equal(loc.data[:, :5], rows[:, :5])
    assert np.all(loc["n_used"] == 0)  # pept has no n_used: 0 = unknown
    assert np.array_equal(loc["cluster_size"], rows[:, 5])
    assert np.array_equal(loc["label"], rows[:, 6])


def test_pept_dialect_reads_back_in_pept(scratch, cli):
    lors = peptflow.simulate(["static position=300,250,300"], max_lors=500, seed=2)
    core = peptflow.Table(lors.data)  # pept's LineData has the 7 core columns
    path = scratch / "for_pept.csv"
    peptflow.write_csv(core, path, dialect="pept")
    header = path.read_text().splitlines()[0]
    assert header == "t x1 y1 z1 x2 y2 z2"
    names, got = pept_read_csv(path)
    assert names == list(peptflow.LOR_COLUMNS)
    assert got.shape == (500, 7) and np.array_equal(got, lors.data)
    # And back into peptflow, and through the CLI's --csv-dialect.
    assert np.array_equal(peptflow.read_lors(path).data, lors.data)
    cli_out = scratch / "cli_pept.csv"
    subprocess.run([cli, "convert", str(path), "-o", str(cli_out), "--csv-dialect", "pept"],
                   check=True, capture_output=True)
    assert cli_out.read_text() == path.read_text()

    loc = peptflow.reconstruct(lors, sample_size=100)
    loc_path = scratch / "points_for_pept.csv"
    peptflow.write_csv(loc, loc_path, dialect="pept")
    names, got = pept_read_csv(loc_path)
    assert names == list(peptflow.LOCATION_COLUMNS)
    assert np.array_equal(got, loc.data) and not np.isnan(got).any()


def test_numpy_header_would_shift_pandas_columns(scratch):
    """Why the pept dialect has no '#': pandas would count '#' as a column name."""
    path = scratch / "hash.csv"
    pept_savetxt(path, np.ones((3, 7)), list(peptflow.LOR_COLUMNS))
    names, got = pept_read_csv(path)
    assert len(names) == 8 and np.isnan(got[:, 7]).all()


# ---------------------------------------------------------------------------- VTK
def vtk_arrays(root, section):
    """{name: (components, values)} of the DataArrays under `section` of the first Piece."""
    piece = root.find("./*/Piece")
    out = {}
    for a in piece.find(section).findall("DataArray"):
        values = np.array(a.text.split(), dtype=float)
        out[a.get("Name")] = (int(a.get("NumberOfComponents", "1")), values)
    return piece, out


def test_trajectories_vtp(scratch):
    lors = peptflow.simulate(["circle centre=300,250,300 radius=60 rev_per_s=1",
                              "static position=200,200,300 activity=1"],
                             duration_ms=2000, seed=4)
    tracks = peptflow.track(peptflow.reconstruct(lors, method="multi", tracers=2),
                            expected_tracers=2)
    path = scratch / "tracks.vtp"
    peptflow.write_vtp(tracks, path)
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "PolyData"
    piece, pd = vtk_arrays(root, "PointData")
    n = len(tracks)
    ids = np.unique(tracks["tracer"])
    assert int(piece.get("NumberOfPoints")) == n
    assert int(piece.get("NumberOfLines")) == len(ids) == 2
    order = np.lexsort((tracks["t"], tracks["tracer"]))  # by tracer, then time
    assert np.array_equal(pd["time"][1], tracks["t"][order])
    assert np.array_equal(pd["tracer"][1], tracks["tracer"][order])
    v = np.column_stack([tracks["vx"], tracks["vy"], tracks["vz"]])[order]
    assert pd["velocity"][0] == 3 and np.array_equal(pd["velocity"][1].reshape(-1, 3), v)
    assert np.allclose(pd["speed"][1], np.linalg.norm(v, axis=1), rtol=1e-15, atol=0)
    _, pts = vtk_arrays(root, "Points")
    assert np.array_equal(pts["Points"][1].reshape(-1, 3), tracks.data[order, 1:4])
    _, lines = vtk_arrays(root, "Lines")
    offsets = lines["offsets"][1]
    counts = np.diff(np.concatenate([[0], offsets]))
    assert list(counts) == [int((tracks["tracer"] == i).sum()) for i in ids]
    assert np.array_equal(lines["connectivity"][1], np.arange(n))


def test_grid_vtu_carries_cell_power(data_dir, scratch):
    vtk_dir = scratch / "vtk"
    s = peptflow.power(data_dir / "mill" / "experiment.ini", vtk_dir=vtk_dir)
    fields = peptflow.bin(data_dir / "mill" / "experiment.ini")
    root = ET.parse(vtk_dir / "grid.vtu").getroot()
    assert root.get("type") == "UnstructuredGrid"
    piece, cd = vtk_arrays(root, "CellData")
    cells = int(piece.get("NumberOfCells"))
    assert cells == 15 * 36
    _, c = vtk_arrays(root, "Cells")
    assert np.all(c["types"][1] == 7) and len(c["offsets"][1]) == cells
    for name in ("3mm", "6mm"):
        f = cd[f"{name}_f"][1]
        assert len(f) == cells and np.allclose(f, fields[name]["f"], rtol=1e-12, atol=0)
        assert cd[f"{name}_velocity"][0] == 3 and len(cd[f"{name}_velocity"][1]) == 3 * cells
        # Summed over all cells, the per-cell power is the cell-wise estimator over all cells.
        total = cd[f"{name}_cell_power_W"][1].sum()
        expected = s["estimators"]["cellwise_all"]["per_class"][name]["power_W"]
        assert total == pytest.approx(expected, rel=1e-9)
        mass = cd[f"{name}_mass_kg"][1].sum()
        assert mass == pytest.approx(s["classes"][0 if name == "3mm" else 1]["mass_kg"]
                                     * f.sum(), rel=1e-12)
    assert "charge_f" in cd


def test_cli_export_vtk(data_dir, scratch, cli):
    out = scratch / "export"
    run = subprocess.run([cli, "export-vtk", "--config", str(data_dir / "mill" / "experiment.ini"),
                          "-o", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    for name in ("grid.vtu", "trajectories_3mm.vtp", "trajectories_6mm.vtp"):
        ET.parse(out / name)  # well-formed XML
    piece, cd = vtk_arrays(ET.parse(out / "grid.vtu").getroot(), "CellData")
    assert "3mm_cell_power_W" in cd  # [mill] speed = 55 rpm is constant
    root = ET.parse(out / "trajectories_3mm.vtp").getroot()
    piece, pd = vtk_arrays(root, "PointData")
    assert int(piece.get("NumberOfLines")) == 3  # three tracers per class
    # Any trajectory file, as it is (here in the camera frame): one polyline per tracer.
    vtp = scratch / "class_3mm.vtp"
    subprocess.run([cli, "export-vtk", "--trajectories", str(data_dir / "mill" / "class_3mm.csv"),
                    "-o", str(vtp)], check=True, capture_output=True)
    rows = peptflow.read_locations(data_dir / "mill" / "class_3mm.csv")
    piece, pd = vtk_arrays(ET.parse(vtp).getroot(), "PointData")
    assert int(piece.get("NumberOfPoints")) == len(rows)
    assert int(piece.get("NumberOfLines")) == len(np.unique(rows["tracer"]))
    assert np.array_equal(np.sort(pd["time"][1]), np.sort(rows["t"]))
    bad = subprocess.run([cli, "export-vtk", "-o", str(out)], capture_output=True, text=True)
    assert bad.returncode == 2 and "--trajectories" in bad.stderr
