#!/usr/bin/env python3
"""Velocity bias of virtual PEPT against the exact DEM velocities, per region of the charge.

Runs `peptflow export-vtk --config` on the DEM sample's virtual-PEPT experiment (the beads
through the simulated camera, reconstruction and tracking) and on the same experiment with
virtual_pept = false (the same beads' exact DEM paths and velocities), both in the mill frame.
Every virtual-PEPT location is compared with the exact velocity of the same bead at the same
time (linear interpolation between dump steps). Regions, from the exact path:
  free flight  the bead's acceleration is within 0.3 g of gravity alone (no contact);
  rising       otherwise, turning with the shell (angular velocity > 0);
  cascade      otherwise, turning against it (angular velocity <= 0).
Per region: the locations, the mean exact speed, the mean virtual-PEPT velocity along the exact
direction over the mean exact speed (the speed ratio), and the mean tangential velocity of each
(mm/ms = m/s, positive with the shell). Pure Python (no numpy); a few seconds per window.

    python3 scripts/velocity-bias.py build/apps/peptflow/peptflow data-samples/dem/small70/experiment.ini
    python3 scripts/velocity-bias.py CLI INI --window 11     # the old default: 11 locations

--window N / --window-ms W set [track] velocity_window(_ms); default: the chain's default
(1/20 revolution, at least 5 locations).
"""
import argparse
import bisect
import math
import os
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

G = 9.81e-3  # mm/ms^2


def arrays(vtp):
    """The named DataArrays of a .vtp written by peptflow (ascii), as lists of floats; the
    first of each name (point data come before the per-line cell data)."""
    root = ET.parse(vtp).getroot()
    out = {}
    for da in root.iter("DataArray"):
        name = da.get("Name")
        if name in out:
            continue
        vals = [float(x) for x in (da.text or "").split()]
        out[name] = (int(da.get("NumberOfComponents") or 1), vals)
    return out


def tracks(vtp):
    """{tracer id: sorted list of (t, (x, y), (vx, vy))} in the mill frame."""
    a = arrays(vtp)
    pts = a["Points"][1]
    t = a["time"][1]
    ids = a["tracer"][1]
    v = a["velocity"][1]
    out = {}
    for i in range(len(t)):
        out.setdefault(ids[i], []).append(
            (t[i], (pts[3 * i], pts[3 * i + 1]), (v[3 * i], v[3 * i + 1])))
    for k in out:
        out[k].sort()
    return out


def export(cli, text, ini_dir, outdir):
    ini = os.path.join(ini_dir, ".velocity-bias.ini")
    with open(ini, "w") as f:
        f.write(text)
    try:
        subprocess.run([cli, "export-vtk", "--config", ini, "-o", outdir], check=True,
                       capture_output=True, text=True)
    finally:
        os.remove(ini)


def with_track(text, key, value):
    if value is None:
        return text
    return text + f"\n[track]\n{key} = {value}\n"


def region(path, j):
    """Region of the exact path at sample j (acceleration by central differences)."""
    lo, hi = max(j - 1, 0), min(j + 1, len(path) - 1)
    dt = path[hi][0] - path[lo][0]
    (x, y), (vx, vy) = path[j][1], path[j][2]
    ax = (path[hi][2][0] - path[lo][2][0]) / dt
    ay = (path[hi][2][1] - path[lo][2][1]) / dt
    if math.hypot(ax, ay + G) < 0.3 * G:
        return "free flight"
    return "rising" if x * vy - y * vx > 0.0 else "cascade"


def compare(vp, exact):
    stats = {}
    for tid, pts in vp.items():
        path = exact[tid]
        times = [p[0] for p in path]
        for t, (x, y), (vx, vy) in pts:
            j = bisect.bisect_left(times, t)
            if j <= 0 or j >= len(path):
                continue
            t0, t1 = times[j - 1], times[j]
            u = (t - t0) / (t1 - t0)
            ex = path[j - 1][2][0] * (1 - u) + path[j][2][0] * u
            ey = path[j - 1][2][1] * (1 - u) + path[j][2][1] * u
            px = path[j - 1][1][0] * (1 - u) + path[j][1][0] * u
            py = path[j - 1][1][1] * (1 - u) + path[j][1][1] * u
            sp = math.hypot(ex, ey)
            if sp == 0.0:
                continue
            reg = region(path, j if u > 0.5 else j - 1)
            r = math.hypot(px, py)
            s = stats.setdefault(reg, [0, 0.0, 0.0, 0.0, 0.0])
            s[0] += 1
            s[1] += sp
            s[2] += (vx * ex + vy * ey) / sp
            s[3] += (px * ey - py * ex) / r
            s[4] += (px * vy - py * vx) / r
    return stats


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cli")
    ap.add_argument("ini")
    ap.add_argument("--window", type=int)
    ap.add_argument("--window-ms", type=float)
    args = ap.parse_args()
    text = open(args.ini).read()
    exact_text = re.sub(r"(?m)^virtual_pept\s*=\s*true", "virtual_pept = false", text)
    vp_text = with_track(text, "velocity_window", args.window)
    vp_text = with_track(vp_text, "velocity_window_ms", args.window_ms)
    ini_dir = os.path.dirname(os.path.abspath(args.ini))
    with tempfile.TemporaryDirectory() as tmp:
        export(args.cli, vp_text, ini_dir, os.path.join(tmp, "vp"))
        export(args.cli, exact_text, ini_dir, os.path.join(tmp, "exact"))
        names = sorted(f for f in os.listdir(os.path.join(tmp, "vp")) if f.endswith(".vtp"))
        total = {}
        for name in names:
            vp = tracks(os.path.join(tmp, "vp", name))
            exact = tracks(os.path.join(tmp, "exact", name))
            for reg, s in compare(vp, exact).items():
                t = total.setdefault(reg, [0, 0.0, 0.0, 0.0, 0.0])
                for k in range(5):
                    t[k] += s[k]
    window = (f"{args.window} locations" if args.window else
              f"{args.window_ms:g} ms" if args.window_ms else "default")
    print(f"velocity window: {window}")
    print("| region | locations | exact speed (m/s) | speed ratio | exact Vt (m/s) | "
          "virtual-PEPT Vt (m/s) | Vt ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for reg in ("rising", "cascade", "free flight"):
        n, sp, along, vt_e, vt_v = total.get(reg, [0, 0, 0, 0, 0])
        if n == 0:
            continue
        # In free flight the mean Vt is near 0 (up the rising side and down again): no ratio.
        ratio = f"{vt_v / vt_e:.3f}" if reg != "free flight" else "–"
        print(f"| {reg} | {n} | {sp / n:.3f} | {along / sp:.3f} | {vt_e / n:.3f} | "
              f"{vt_v / n:.3f} | {ratio} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
