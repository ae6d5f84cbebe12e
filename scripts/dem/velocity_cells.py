#!/usr/bin/env python3
"""The velocity chain cell by cell: virtual-PEPT fields against the exact DEM fields.

    velocity_cells.py SAMPLE_DIR --case CASE_DIR --peptflow CLI --out PREFIX

SAMPLE_DIR is a sample of scripts/dem/make_vpept_sample.py (data-samples/dem/small70),
CASE_DIR the raw run it was cut from (for the fields of every bead). Four `peptflow power`
runs over the same whole revolutions give the charge's cells (cells.csv, class `charge`,
mass-weighted over the classes):
  all beads     every bead of the run's 10 ms dump with its own velocity (the exact field);
  same beads    the exact DEM paths and velocities of the sample's beads;
  vPEPT         the sample's beads through virtual PEPT as experiment.ini has it;
  vPEPT 10 kHz  the same at the camera's default 10,000 LoRs/s.
Regions, from the all-bead field (the rules of power::charge_state): free flight, cells below
5 % of the largest occupancy density; rising, the other cells turning with the shell
(mean tangential velocity > 0); cascade, the rest. Per region and run: the occupancy
(sum of f), the occupancy-weighted mean tangential velocity Vt and angular velocity omega
(ratio to all beads), and the region's share of the cell-wise sum over all cells
(sum of M f g X omega). Writes PREFIX.md (tables), PREFIX.csv and PREFIX.svg (maps of
occupancy density, Vt and omega/Omega for all beads and the two cameras). Standard library.
"""

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from validate import class_contents, experiment_ini  # noqa: E402

RUNS = ("all beads", "same beads", "vPEPT", "vPEPT 10 kHz")


def absolute_ini(text, base):
    """Experiment text with data/torque_log paths made absolute (relative to base)."""
    def fix(m):
        p = m.group(2)
        return m.group(1) + (p if os.path.isabs(p) else os.path.join(base, p))
    return re.sub(r"^((?:data|torque_log) = )(\S+)", fix, text, flags=re.M)


def run_cells(peptflow, text, work, name):
    ini = os.path.join(work, name + ".ini")
    with open(ini, "w") as f:
        f.write(text)
    out = os.path.join(work, name)
    p = subprocess.run([peptflow, "power", ini, "-o", out, "--no-bench"], capture_output=True,
                       text=True)
    if p.returncode != 0:
        raise SystemExit("velocity_cells.py: peptflow power %s failed:\n%s" % (ini, p.stderr))
    cells = {}
    with open(os.path.join(out, "cells.csv")) as f:
        for r in csv.DictReader(f):
            if r["class"] == "charge":
                cells[(int(r["ir"]), int(r["it"]))] = {k: float(r[k]) for k in (
                    "x_mm", "y_mm", "area_mm2", "f", "vt", "omega", "cell_power_W")}
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    return cells, summary


def regions(cells):
    dens = {k: c["f"] / c["area_mm2"] for k, c in cells.items()}
    top = max(dens.values())
    out = {}
    for k, c in cells.items():
        if c["f"] <= 0.0:
            continue
        if dens[k] < 0.05 * top:
            out[k] = "free flight"
        else:
            out[k] = "rising" if c["vt"] > 0.0 else "cascade"
    return out


def region_table(fields, reg, omega_mill):
    """rows: (region, run, occupancy, Vt, omega/Omega, power share) and their ratios."""
    rows = []
    total_power = sum(c["cell_power_W"] for c in fields["all beads"].values())
    for region in ("rising", "cascade", "free flight", "all cells"):
        keys = [k for k, r in reg.items() if region in (r, "all cells")]
        ref = None
        for run in RUNS:
            cells = fields[run]
            f = sum(cells[k]["f"] for k in keys)
            vt = sum(cells[k]["f"] * cells[k]["vt"] for k in keys) / f if f > 0 else float("nan")
            om = sum(cells[k]["f"] * cells[k]["omega"] for k in keys) / f if f > 0 else float("nan")
            pw = sum(cells[k]["cell_power_W"] for k in keys)
            # Cell by cell: the occupancy-weighted rms difference of Vt from all beads.
            ref_cells = fields["all beads"]
            rms = math.sqrt(sum(ref_cells[k]["f"] * (cells[k]["vt"] - ref_cells[k]["vt"]) ** 2
                                for k in keys) / sum(ref_cells[k]["f"] for k in keys))
            row = {"region": region, "run": run, "cells": len(keys), "f": f, "vt": vt,
                   "omega_ratio": om / omega_mill, "power_W": pw, "power_share": pw / total_power,
                   "vt_rms": rms}
            if ref is None:
                ref = row
            for q in ("f", "vt", "omega_ratio", "power_W"):
                row[q + "_rel"] = row[q] / ref[q] if ref[q] else float("nan")
            rows.append(row)
    return rows


def colour(v, lo, hi, diverging):
    """Hex colour of v on [lo, hi]: white -> dark blue, or blue - white - red (0 white)."""
    if v != v:
        return "#dddddd"
    if diverging:
        s = max(-1.0, min(1.0, v / max(abs(lo), abs(hi))))
        a, b = (s, (215, 48, 39)) if s >= 0 else (-s, (33, 102, 172))
    else:
        a, b = max(0.0, min(1.0, (v - lo) / (hi - lo))), (8, 48, 107)
    r, g, bl = (int(255 + a * (c - 255)) for c in b)
    return "#%02x%02x%02x" % (r, g, bl)


def sector(scale, r0, r1, t0, t1):
    """SVG path of the annular sector r0..r1 (mm), t0..t1 (rad) of the mill frame (Y up)
    about the origin, as a polygon (10-degree sectors)."""
    pts = [(r0, t0), (r1, t0), (r1, 0.5 * (t0 + t1)), (r1, t1), (r0, t1)]
    return "M" + " ".join("%.1f %.1f" % (scale * r * math.cos(t), -scale * r * math.sin(t))
                          for r, t in pts) + "Z"


def write_svg(fields, reg, path, radius_mm, nr, nt, omega_mill):
    runs = ("all beads", "vPEPT", "vPEPT 10 kHz")
    size, pad, top = 210, 18, 40
    rows = [("occupancy density (1/m²)", lambda c: 1e6 * c["f"] / c["area_mm2"], False),
            ("Vt (m/s, + with the shell)", lambda c: c["vt"], True),
            ("ω/Ω", lambda c: c["omega"] / omega_mill, True)]
    w, h = pad + len(runs) * (size + pad), top + len(rows) * (size + 30)
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" '
           'font-family="sans-serif" font-size="12">' % (w, h),
           '<style>.r{stroke:#000;stroke-width:0.4}</style>',
           '<rect width="100%" height="100%" fill="white"/>',
           '<text x="%d" y="16" font-size="13">Charge fields per cell: all beads (exact DEM) and '
           'virtual PEPT of 90 beads (30 and 10 kLoR/s)</text>' % pad]
    scale = (size / 2 - 4) / radius_mm
    dr, dt = radius_mm / nr, 2 * math.pi / nt
    # Each cell's shape once; the maps use it with their colours.
    out.append("<defs>")
    for ir, it in sorted(reg):
        out.append('<path id="c%d_%d" d="%s"/>' % (ir, it, sector(
            scale, ir * dr, (ir + 1) * dr, -math.pi + it * dt, -math.pi + (it + 1) * dt)))
    out.append("</defs>")
    for j, (label, fn, div) in enumerate(rows):
        vals = [fn(c) for c in fields["all beads"].values() if c["f"] > 0]
        lo, hi = (min(vals), max(vals)) if not div else (-1.5, 1.5)
        if div and j == 1:
            lo, hi = -max(abs(v) for v in vals), max(abs(v) for v in vals)
        y0 = top + j * (size + 30)
        out.append('<text x="%d" y="%d">%s (scale %.3g..%.3g; grey: no data)</text>' %
                   (pad, y0 + 10, label, lo, hi))
        for i, run in enumerate(runs):
            cx, cy = pad + i * (size + pad) + size / 2, y0 + 18 + size / 2
            out.append('<text x="%.0f" y="%.0f" text-anchor="middle">%s</text>' %
                       (cx, y0 + size + 26, run))
            out.append('<g transform="translate(%.1f %.1f)">' % (cx, cy))
            out.append('<circle r="%.1f" fill="none" stroke="#888"/>' % (scale * radius_mm))
            for (ir, it) in sorted(reg):
                c = fields[run].get((ir, it))
                fill = colour(fn(c), lo, hi, div) if c and c["f"] > 0 else "#bbbbbb"
                rim = ' class="r"' if reg[(ir, it)] == "rising" else ""
                out.append('<use href="#c%d_%d" fill="%s"%s/>' % (ir, it, fill, rim))
            out.append("</g>")
    out.append('<text x="%d" y="%d" font-size="10">Mill frame: X right (the rising side), Y up; '
               'outlined cells: the rising region of the all-bead field.</text>' % (pad, h - 4))
    out.append("</svg>")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(out) + "\n")
    os.replace(tmp, path)


def write_tables(rows, prefix, args, summary):
    tmp = prefix + ".csv.tmp"
    keys = ["region", "run", "cells", "f", "f_rel", "vt", "vt_rel", "vt_rms", "omega_ratio",
            "omega_ratio_rel", "power_W", "power_W_rel", "power_share"]
    with open(tmp, "w") as f:
        f.write(",".join(keys) + "\n")
        for r in rows:
            f.write(",".join(str(r[k]) if isinstance(r[k], (str, int)) else "%.6g" % r[k]
                             for k in keys) + "\n")
    os.replace(tmp, prefix + ".csv")
    m = summary["measured"]
    lines = [
        "# The velocity chain cell by cell (small mill, 70 % of critical speed)", "",
        "Made by `scripts/dem/velocity_cells.py %s --case %s --peptflow CLI --out %s` "
        "(docs/dem.md): the charge's cells (polar grid 15 × 36, mass-weighted over the three "
        "classes) over the %d whole revolutions %.3f–%.3f s, for every bead of the run (the "
        "exact DEM field), the exact paths of the sample's 90 beads, and those beads through "
        "virtual PEPT at 30,000 LoRs/s (the sample's camera, 150 locations/s) and at the "
        "default 10,000 (40 locations/s). Figure: [%s.svg](%s.svg)." % (
            args.sample, args.case, args.out, m["revolutions"], m["t_begin_s"], m["t_end_s"],
            os.path.basename(prefix), os.path.basename(prefix)), "",
        "Regions from the all-bead field: free flight, cells below 5 % of the largest "
        "occupancy density; rising, the other cells whose mean tangential velocity Vt is "
        "positive (with the shell); cascade, the rest. Vt and ω are occupancy-weighted means "
        "over the region's cells; 'rms ΔVt' is the occupancy-weighted rms over the cells of "
        "Vt minus its all-bead value; 'Σ m g X ω' is the region's part of the cell-wise sum "
        "over all cells (`cellwise_all`). Ratios are to all beads.", "",
        "| region | cells | data | occupancy | ratio | Vt (m/s) | ratio | rms ΔVt (m/s) | "
        "ω/Ω | ratio | Σ m g X ω (W) | ratio |",
        "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append("| %s | %d | %s | %.4f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.4f | "
                     "%.3f |" % (r["region"], r["cells"], r["run"], r["f"], r["f_rel"], r["vt"],
                                 r["vt_rel"], r["vt_rms"], r["omega_ratio"],
                                 r["omega_ratio_rel"], r["power_W"], r["power_W_rel"]))
    tmp = prefix + ".md.tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, prefix + ".md")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sample")
    ap.add_argument("--case", required=True, help="the raw run (dump.mill of every bead)")
    ap.add_argument("--peptflow", required=True)
    ap.add_argument("--out", required=True, help="output prefix (PREFIX.md, .csv, .svg)")
    args = ap.parse_args(argv)
    sample, case = os.path.abspath(args.sample), os.path.abspath(args.case)
    with open(os.path.join(case, "case.json")) as f:
        meta = json.load(f)
    with open(os.path.join(sample, "experiment.ini")) as f:
        vpept = absolute_ini(f.read(), sample)
    begin = float(re.search(r"^begin = (\S+)", vpept, flags=re.M).group(1))
    mass, diam, _ = class_contents(case, meta)
    classes = [{"name": "%gmm" % diam[t], "type": t, "data": os.path.join(case, "dump.mill")}
               for t in sorted(mass)]
    all_text = absolute_ini(experiment_ini(meta, mass, diam, classes, begin, "all beads"), sample)
    texts = {"all beads": all_text,
             "same beads": vpept.replace("virtual_pept = true", "virtual_pept = false"),
             "vPEPT": vpept,
             "vPEPT 10 kHz": re.sub(r"^lor_rate_per_s = .*$", "lor_rate_per_s = 10000", vpept,
                                    flags=re.M)}
    fields = {}
    with tempfile.TemporaryDirectory() as work:
        for i, run in enumerate(RUNS):
            fields[run], summary = run_cells(args.peptflow, texts[run], work, "run%d" % i)
    reg = regions(fields["all beads"])
    omega_mill = meta["omega_rad_s"]
    rows = region_table(fields, reg, omega_mill)
    write_tables(rows, args.out, args, summary)
    nr = 1 + max(k[0] for k in fields["all beads"])
    nt = 1 + max(k[1] for k in fields["all beads"])
    write_svg(fields, reg, args.out + ".svg", 500.0 * meta["D"], nr, nt, omega_mill)
    for r in rows:
        print("%-12s %-13s f %.4f (%.3f)  Vt %.3f (%.3f)  omega/Omega %.3f (%.3f)  P %.4f (%.3f)"
              % (r["region"], r["run"], r["f"], r["f_rel"], r["vt"], r["vt_rel"],
                 r["omega_ratio"], r["omega_ratio_rel"], r["power_W"], r["power_W_rel"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
