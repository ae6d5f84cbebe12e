#!/usr/bin/env python3
"""Notebook-style example: the power report of data-samples/mill/experiment.ini from Python.

Run it from the repository with the module on the path, e.g.

    PYTHONPATH=build/python python3 docs/examples/power_report.py [OUTDIR]

Each "cell" below is what a notebook cell would hold. It writes OUTDIR/report (the same
report.html, summary.json, estimators.csv and cells.csv as `peptflow power`) and
OUTDIR/vtk/grid.vtu for ParaView, and prints the table `peptflow power` prints.
"""
import pathlib
import sys
import tempfile

import numpy as np

import peptflow

# %% The experiment: the sample in data-samples/mill (two size classes, a torque log).
repo = pathlib.Path(__file__).resolve().parents[2]
config = repo / "data-samples" / "mill" / "experiment.ini"
out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(tempfile.mkdtemp())

# %% Run the whole chain: read, track, bin, every estimator, the measured power.
summary = peptflow.power(config, report_dir=out / "report", vtk_dir=out / "vtk")

# %% The measured net power against every estimator (W), as `peptflow power` prints it.
m = summary["measured"]
print(f"measured net power: {m['net_power_W']:.3f} +- {m['stderr_W']:.3f} W "
      f"({m['revolutions']} revolutions at {m['mean_speed_rpm']:.2f} rpm)")
print(f"{'estimator':<18} {'power (W)':>12} {'stderr':>10} {'agrees':>8}")
for name, e in summary["estimators"].items():
    if e["computed"]:
        print(f"{name:<18} {e['power_W']:>12.3f} {e['stderr_W']:>10.3f} "
              f"{'yes' if e['agrees'] else 'no':>8}")
r = summary["regime"]
print(f"regime: {r['fraction_of_critical']:.3f} of critical speed, Fr = {r['froude']:.4f}, "
      f"filling {r['filling_degree']:.3f}")

# %% The cell fields of one class, as numpy arrays (occupancy, velocity, ...).
fields = peptflow.bin(config)
f = fields["6mm"]
busiest = int(np.argmax(f["f"]))
print(f"6mm: busiest cell {busiest} at X = {f['x_mm'][busiest]:.1f} mm, "
      f"Y = {f['y_mm'][busiest]:.1f} mm holds {100 * f['f'][busiest]:.2f} % of the time")

print(f"report: {out / 'report' / 'report.html'}")
print(f"ParaView: {out / 'vtk' / 'grid.vtu'}")
