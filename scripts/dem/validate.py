#!/usr/bin/env python3
"""DEM validation of every power estimator against the LIGGGHTS shell torque.

For each LIGGGHTS case directory (written by scripts/dem/run_case.sh with the `lab` preset,
so with tracers.mill), this script

  1. converts the shell torque log into the torque log of `peptflow power`: the torque the
     drive must supply, T = -T_y (N m), at the centre time of each averaging block, with
     t = 0 at the start of rotation;
  2. writes two experiment configurations beside it: `all.ini` (every bead of each class
     from dump.mill, with the dumped velocities) and `vpept.ini` (every virtual-PEPT
     candidate bead of each class from tracers.mill through the simulated camera,
     reconstruction and tracking), plus `single_K.ini`: one virtual tracer per class (the
     K-th candidate of each class), for the scatter of a single-tracer experiment;
  3. runs `peptflow power` on each and collects summary.json;
  4. writes the validation table (Markdown and CSV) to --out.

The analysed span starts --discard seconds after the shell starts turning (full speed from
rest gives a transient) and ends with the run. The DEM shell power is peptflow's
"measured" power of that torque log over whole revolutions, one revolution per block, so
the estimators are compared with it exactly as with a torque transducer.

Only the Python standard library is used.

    validate.py --peptflow build/apps/peptflow/peptflow --out docs/dem-validation \
        /work/dem-runs/lab50 /work/dem-runs/lab70 /work/dem-runs/lab90
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time

ESTIMATORS = ["cellwise_all", "cellwise_rising", "cellwise_en_masse", "lever_arm", "energy"]


def first_frame(path):
    """(columns, rows) of the first step of a LIGGGHTS dump custom file."""
    with open(path) as f:
        n = None
        cols = None
        rows = []
        for line in f:
            if line.startswith("ITEM: NUMBER OF ATOMS"):
                n = int(next(f))
            elif line.startswith("ITEM: ATOMS"):
                cols = line.split()[2:]
                for _ in range(n):
                    rows.append([float(v) for v in next(f).split()])
                return cols, rows
    raise SystemExit("validate.py: %s: no ITEM: ATOMS block" % path)


def class_contents(case_dir, meta):
    """Per type: mass of its beads (kg) and bead diameter (mm) from the first dump step, and
    the virtual-PEPT candidate ids from tracers.mill."""
    cols, rows = first_frame(os.path.join(case_dir, "dump.mill"))
    it, ir = cols.index("type"), cols.index("radius")
    mass, diam = {}, {}
    for r in rows:
        k = int(r[it])
        rho = meta["densities"][k - 1]
        mass[k] = mass.get(k, 0.0) + rho * 4.0 / 3.0 * math.pi * r[ir] ** 3
        diam[k] = 2000.0 * r[ir]
    cols, rows = first_frame(os.path.join(case_dir, "tracers.mill"))
    iid, it = cols.index("id"), cols.index("type")
    tracers = {}
    for r in rows:
        tracers.setdefault(int(r[it]), []).append(int(r[iid]))
    for k in tracers:
        tracers[k].sort()
    return mass, diam, tracers


def write_torque_csv(case_dir, meta, out_path, t_min=0.0):
    """torque.txt (step Fx Fy Fz Tx Ty Tz, block means ending at step) -> time_s, torque_Nm:
    the drive torque -T_y at the centre time of each block, t = 0 at the start of rotation,
    rows from t_min (s) on. Returns the number of rows written."""
    dt = meta["dt"]
    n = meta["torque_steps"]
    start = meta["rotation_start_step"]
    rows = []
    with open(os.path.join(case_dir, "torque.txt")) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            v = line.split()
            step = int(v[0])
            t = (step - start - 0.5 * n) * dt
            if t < t_min:
                continue
            rows.append((t, -float(v[5])))
    tmp = out_path + ".tmp"
    with open(tmp, "w") as f:
        f.write("time_s,torque_Nm\n")
        for t, tq in rows:
            f.write("%.6f,%.9g\n" % (t, tq))
    os.replace(tmp, out_path)
    return len(rows)


def experiment_ini(meta, mass, diam, classes, discard_s, title):
    """Text of an experiment configuration in the DEM frame (axis +y, up +z, ccw)."""
    L_mm = 1000.0 * meta["L"]
    lines = [
        "# %s" % title,
        "# Written by scripts/dem/validate.py. DEM frame: mill axis +y through the origin,",
        "# gravity -z, the shell turns +omega about +y (ccw); lengths in the dumps are m.",
        "",
        "[mill]",
        "centre = 0,%g,0" % (L_mm / 2),
        "axis = 0,1,0",
        "up = 0,0,1",
        "diameter = %g" % (1000.0 * meta["D"]),
        "length = %g" % L_mm,
        "speed = %.9g" % meta["speed_rpm"],
        "rotation = ccw",
        "",
        "[charge]",
        "bulk_density = %g" % (meta["bulk_fraction"] * meta["densities"][0]),
        "",
    ]
    for c in classes:
        lines += ["[class]", "name = %s" % c["name"], "diameter = %g" % diam[c["type"]],
                  "mass = %.9g" % mass[c["type"]], "data = %s" % c["data"],
                  "select_type = %d" % c["type"],
                  "dem_dt_s = %.9g" % meta["dt"],
                  "dem_step_origin = %d" % meta["rotation_start_step"]]
        if c.get("tracer_ids"):
            lines.append("tracer_ids = %s" % ",".join(str(i) for i in c["tracer_ids"]))
            lines.append("virtual_pept = true")
        lines.append("")
    lines += [
        "[measurement]",
        "torque_log = torque.csv       # -T_y of the LIGGGHTS shell torque",
        "empty_torque = 0              # DEM: no bearing friction",
        "revolutions_per_block = 1",
        "",
        "[grid]",
        "kind = polar",
        "nr = 15",
        "ntheta = 36",
        "",
        "[blocks]",
        "count = 8",
        "",
        "[time]",
        "begin = %g" % discard_s,
        "end = %g" % meta["rotate"],
        "",
    ]
    return "\n".join(lines)


def run_power(peptflow, ini, outdir):
    t0 = time.time()
    p = subprocess.run([peptflow, "power", ini, "-o", outdir, "--no-bench"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        # Older CLIs have no --no-bench.
        p = subprocess.run([peptflow, "power", ini, "-o", outdir], capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit("validate.py: peptflow power %s failed:\n%s" % (ini, p.stderr))
    with open(os.path.join(outdir, "summary.json")) as f:
        return json.load(f), time.time() - t0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cases", nargs="+")
    ap.add_argument("--peptflow", required=True)
    ap.add_argument("--out", required=True, help="output prefix: writes OUT.md and OUT.csv")
    ap.add_argument("--discard", type=float, default=1.5, help="start-up transient (s)")
    ap.add_argument("--singles", type=int, default=5,
                    help="single-tracer experiments per case (K-th candidate of each class)")
    args = ap.parse_args(argv)
    peptflow = os.path.abspath(args.peptflow)

    results = []
    for case_dir in args.cases:
        case_dir = os.path.abspath(case_dir)
        with open(os.path.join(case_dir, "case.json")) as f:
            meta = json.load(f)
        mass, diam, tracers = class_contents(case_dir, meta)
        write_torque_csv(case_dir, meta, os.path.join(case_dir, "torque.csv"))
        types = sorted(mass)
        names = {k: "%gmm" % diam[k] for k in types}
        base = [dict(name=names[k], type=k) for k in types]
        runs = {}
        cfg = [dict(c, data="dump.mill") for c in base]
        runs["all"] = ("all particles", cfg)
        cfg = [dict(c, data="tracers.mill", tracer_ids=tracers.get(c["type"], [])) for c in base]
        runs["vpept"] = ("virtual PEPT, every candidate tracer", cfg)
        nsingle = min([args.singles] + [len(tracers.get(k, [])) for k in types])
        for j in range(nsingle):
            cfg = [dict(c, data="tracers.mill", tracer_ids=[tracers[c["type"]][j]]) for c in base]
            runs["single_%d" % j] = ("virtual PEPT, tracer %d of each class" % j, cfg)
        wall_file = os.path.join(case_dir, "wall_seconds.txt")
        wall = open(wall_file).read().strip() if os.path.exists(wall_file) else "?"
        case = dict(case=os.path.basename(case_dir), meta=meta, mass=mass, tracers=tracers,
                    runs={}, wall=wall)
        for key, (title, cfg) in runs.items():
            ini = os.path.join(case_dir, key + ".ini")
            text = experiment_ini(meta, mass, diam, cfg, args.discard,
                                  "%s: %s, %.0f%% of critical speed" %
                                  (os.path.basename(case_dir), title, 100 * meta["speed"]))
            with open(ini, "w") as f:
                f.write(text)
            summary, wall = run_power(peptflow, ini, os.path.join(case_dir, "out_" + key))
            case["runs"][key] = dict(summary=summary, wall_s=wall)
            print("%s %s: %.1f s" % (case["case"], key, wall), file=sys.stderr)
        results.append(case)
    write_tables(results, args.out)
    return 0


def fmt_pe(p, e):
    return "%.3f ± %.3f" % (p, e)


def write_tables(results, out):
    rows = []
    for case in results:
        meta = case["meta"]
        all_s = case["runs"]["all"]["summary"]
        meas = all_s["measured"]
        singles = [k for k in case["runs"] if k.startswith("single_")]
        for est in ESTIMATORS:
            for key, label in (("all", "all particles"), ("vpept", "virtual PEPT (pooled)")):
                e = case["runs"][key]["summary"]["estimators"][est]
                if not e.get("computed", True):
                    continue
                rows.append(dict(case=case["case"], speed_frac=meta["speed"],
                                 speed_rpm=meta["speed_rpm"], estimator=est, data=label,
                                 dem_W=meas["net_power_W"], dem_se_W=meas["stderr_W"],
                                 power_W=e["power_W"], stderr_W=e["stderr_W"],
                                 ratio=e["power_W"] / meas["net_power_W"],
                                 agrees=e["agrees"],
                                 tracers=sum(len(v) for v in case["tracers"].values())
                                 if key == "vpept" else 0))
            vals = [case["runs"][k]["summary"]["estimators"][est]["power_W"] for k in singles]
            if len(vals) >= 2:
                m = sum(vals) / len(vals)
                sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1))
                rows.append(dict(case=case["case"], speed_frac=meta["speed"],
                                 speed_rpm=meta["speed_rpm"], estimator=est,
                                 data="single tracer per class (mean, sd of %d)" % len(vals),
                                 dem_W=meas["net_power_W"], dem_se_W=meas["stderr_W"],
                                 power_W=m, stderr_W=sd, ratio=m / meas["net_power_W"],
                                 agrees=abs(m - meas["net_power_W"]) < 2 * math.hypot(
                                     sd, meas["stderr_W"]), tracers=len(vals)))
    tmp = out + ".csv.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        for r in rows:
            w.writerow(r)
    os.replace(tmp, out + ".csv")

    md = ["# DEM validation: power estimators against the LIGGGHTS shell torque", "",
          "Made by `scripts/dem/validate.py` (see docs/dem.md). DEM power: -T_y ω of the "
          "shell torque after the start-up transient, whole revolutions, one revolution per "
          "block (standard error). Estimators: `peptflow power` on all beads of each class "
          "(dumped positions and velocities) and on virtual PEPT (candidate beads through "
          "the simulated camera, reconstruction and tracking). 'agrees': within 2 combined "
          "standard errors.", ""]
    for case in results:
        meta = case["meta"]
        s = case["runs"]["all"]["summary"]
        meas = s["measured"]
        reg = s.get("regime", {})
        md.append("## %s: %.0f%% of critical speed (%.2f rpm)" %
                  (case["case"], 100 * meta["speed"], meta["speed_rpm"]))
        md.append("")
        md.append("DEM shell power %s W over %d revolutions; charge %.3f kg; "
                  "regime %s; Froude number %.3f; LIGGGHTS wall time %s s." %
                  (fmt_pe(meas["net_power_W"], meas["stderr_W"]), meas["revolutions"],
                   sum(case["mass"].values()), "/".join(reg.get("mellmann", ["?"])),
                   reg.get("froude", float("nan")), case["wall"]))
        md.append("")
        md.append("| estimator | data | power (W) | ratio to DEM | agrees |")
        md.append("|---|---|---:|---:|---|")
        for r in rows:
            if r["case"] != case["case"]:
                continue
            md.append("| %s | %s | %s | %.3f | %s |" %
                      (r["estimator"], r["data"], fmt_pe(r["power_W"], r["stderr_W"]),
                       r["ratio"], "yes" if r["agrees"] else "no"))
        md.append("")
    md.append("## Summary: mean |ratio − 1| over the speeds")
    md.append("")
    md.append("| estimator | all particles | virtual PEPT (pooled) |")
    md.append("|---|---:|---:|")
    for est in ESTIMATORS:
        cells = []
        for label in ("all particles", "virtual PEPT (pooled)"):
            v = [abs(r["ratio"] - 1) for r in rows if r["estimator"] == est and r["data"] == label]
            cells.append("%.3f" % (sum(v) / len(v)) if v else "—")
        md.append("| %s | %s | %s |" % (est, cells[0], cells[1]))
    md.append("")
    tmp = out + ".md.tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(md))
    os.replace(tmp, out + ".md")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
