#!/usr/bin/env python3
"""Notebook-style example: pept objects in, peptflow in the middle, pept objects out.

Run it from anywhere with the module installed (pip install ., the Debian package) or
from the build tree:

    PYTHONPATH=build/python python3 docs/examples/pept_notebook.py [OUTDIR]

Each "cell" below is what a Jupyter cell would hold; in Jupyter the last expression of a
cell is shown through its ``_repr_html_`` / ``_repr_svg_``. So that the script shows the
same outside a notebook, it collects those representations into OUTDIR/notebook.html (open
it in a browser) and saves the power figures as OUTDIR/figures/*.svg. pept is used when it
is installed; otherwise a two-attribute stand-in takes the place of pept.LineData, which
is all peptflow reads of it (``.lines`` and ``.columns``).
"""
import html
import pathlib
import sys
import tempfile

import numpy as np

import peptflow

out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(tempfile.mkdtemp())
out.mkdir(parents=True, exist_ok=True)
shown = []  # what a notebook would display, in order


def display(obj, title):
    """Jupyter's display(), written down: the HTML or SVG a notebook would render."""
    rich = obj._repr_html_() if hasattr(obj, "_repr_html_") else obj._repr_svg_()
    shown.append(f"<h2>{html.escape(title)}</h2>\n{rich}")


# %% LoRs as a pept user has them: a pept.LineData (here of a simulated recording: one
# tracer on a 60 mm circle at 1 rev/s, the standard scene, 2 s).
try:
    import pept
    LineData = pept.LineData
except ImportError:
    pept = None

    class LineData:
        """Stand-in for pept.LineData: what peptflow reads of it."""

        def __init__(self, lines, columns):
            self.lines, self.columns = np.asarray(lines, dtype=float), list(columns)

recording = peptflow.simulate(["circle centre=300,250,300 radius=60 rev_per_s=1"],
                              duration_ms=2000)
lines = LineData(recording.lines, columns=recording.columns)  # t, x1 ... z2, origin

# %% peptflow takes the LineData as it is: Birmingham method, then tracking.
locations = peptflow.reconstruct(lines, method="birmingham", sample_size=200)
tracks = peptflow.track(locations, expected_tracers=1)
display(tracks, "Trajectory (a peptflow.Table)")
speed = np.hypot(tracks["vx"], tracks["vy"])
radius = np.hypot(tracks["x"] - 300, tracks["y"] - 250)
print(f"{len(tracks)} locations, median speed {np.median(speed):.3f} m/s (true 0.377), "
      f"median radius {np.median(radius):.1f} mm (true 60)")

# %% ... and hands the result back: every column, named, as pept's PointData holds them.
print(f"tracks.points: {tracks.points.shape}, columns {tracks.columns}")
if pept is not None:
    points = tracks.to_pept()  # a pept.PointData, for pept's plots and further stages
    print(f"pept.PointData with {len(points.points)} points")

# %% The mill-power chain of the bundled synthetic experiment: the result is the summary
# dict, shown as a table; its figures are the report's SVG.
config = pathlib.Path(__file__).resolve().parents[2] / "data-samples" / "mill" / "experiment.ini"
result = peptflow.power(config)
display(result, "Mill power (a peptflow.PowerResult)")
lever, m = result["estimators"]["lever_arm"], result["measured"]
print(f"lever arm {lever['power_W']:.3f} W against measured {m['net_power_W']:.3f} W: "
      f"{'agree' if lever['agrees'] else 'differ'} within 2 sigma")

# %% The figures: in a notebook `result.figures[1]` shows the occupancy map of a class.
(out / "figures").mkdir(exist_ok=True)
for i, fig in enumerate(result.figures):
    fig.save(out / "figures" / f"{i:02d}.svg")
    display(fig, fig.title)
print(f"{len(result.figures)} figures: {', '.join(f.title for f in result.figures[:4])}, ...")

page = out / "notebook.html"
page.write_text("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>peptflow notebook"
                "</title></head><body>\n" + "\n".join(shown) + "\n</body></html>\n",
                encoding="utf-8")
print(f"notebook page: {page}")
