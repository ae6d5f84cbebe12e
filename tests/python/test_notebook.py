"""What a notebook shows: tables and the power result as HTML, figures as SVG."""
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import peptflow

SVG = "{http://www.w3.org/2000/svg}svg"


def test_table_html_shows_columns_and_first_and_last_rows():
    lors = peptflow.simulate(["static position=300,250,300"], max_lors=100)
    html = lors._repr_html_()
    assert "100 rows &times; 8 columns" in html
    for c in lors.columns:
        assert f"<th>{c}</th>" in html
    assert f"<td>{lors.data[0, 1]:.6g}</td>" in html  # first row
    assert f"<td>{lors.data[99, 6]:.6g}</td>" in html  # last row
    assert "<th>4</th>" in html and "<th>95</th>" in html and "<th>50</th>" not in html
    assert html.count("<tr>") == 1 + 5 + 1 + 5  # header, 5 rows, the ellipsis row, 5 rows
    ET.fromstring(html.replace("&times;", "x").replace("&hellip;", "..."))  # well-formed


def test_short_table_shows_every_row():
    loc = peptflow.Table(np.arange(18, dtype=float).reshape(3, 6))
    html = loc._repr_html_()
    assert html.count("<tr>") == 4 and "&hellip;" not in html


@pytest.fixture(scope="module")
def result(data_dir):
    return peptflow.power(data_dir / "mill" / "experiment.ini")


def test_power_result_is_the_summary_and_shows_as_html(result):
    assert isinstance(result, dict) and isinstance(result, peptflow.PowerResult)
    lever = result["estimators"]["lever_arm"]
    m = result["measured"]
    html = result._repr_html_()
    assert "lever_arm" in html and "cellwise_rising" in html
    assert f"{m['net_power_W']:.3f}" in html and f"{lever['power_W']:.3f}" in html
    # The ratio column: the estimator over the measured power, as printed.
    assert f"{lever['power_W'] / m['net_power_W']:.3f}" in html
    assert html.count("<svg") == 1  # the power figure inline


def test_power_result_figures_are_the_reports_svg(result, scratch):
    titles = [f.title for f in result.figures]
    assert titles[0] == "Measured against estimated power"
    # Per class (two in the sample) and for the whole charge: occupancy, velocity and cell power maps.
    for t in ("occupancy", "velocity", "cell power"):
        assert sum(t in x for x in titles) == 3, titles
    for f in result.figures:
        root = ET.fromstring(f._repr_svg_())
        assert root.tag == SVG and float(root.get("width")) > 0
    path = scratch / "power.svg"
    result.figure("Measured").save(path)
    assert path.read_text() == result.figures[0].svg
    with pytest.raises(KeyError, match="no figure titled"):
        result.figure("no such figure")


def test_pept_notebook_example(source_dir, scratch):
    """docs/examples/pept_notebook.py runs and shows what it says."""
    import os
    import pathlib
    import re
    import subprocess
    import sys
    env = dict(os.environ, PYTHONPATH=str(pathlib.Path(peptflow.__file__).resolve().parents[1]))
    run = subprocess.run([sys.executable, str(source_dir / "docs" / "examples" / "pept_notebook.py"),
                          str(scratch)], capture_output=True, text=True, env=env)
    assert run.returncode == 0, run.stderr
    m = re.search(r"(\d+) locations, median speed ([0-9.]+) m/s \(true 0.377\), "
                  r"median radius ([0-9.]+) mm", run.stdout)
    assert m, run.stdout
    # 60 mm circle at 1 rev/s: 0.377 m/s, read 1.7 % low by the velocity fit over 11
    # locations (0.8 rad of the circle: (omega T)^2 / 10); the radius of a sample's mean
    # point is short by the chord effect of its ~12 ms (0.02 %) plus the location noise.
    assert abs(float(m.group(2)) - 0.377) < 0.012 and abs(float(m.group(3)) - 60) < 1
    assert "agree within 2 sigma" in run.stdout
    page = (scratch / "notebook.html").read_text()
    assert page.count("<svg") == 1 + len(list((scratch / "figures").glob("*.svg")))
    assert "peptflow.Table: locations" in page and "lever_arm" in page
