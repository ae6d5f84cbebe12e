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


def class_torque_series(case_dir, meta):
    """torque_types.txt (step, T_y of each type's copy of the shell mesh) -> {type: [(t, -T_k)]}:
    each class's share of the drive torque at the centre time of each block, t = 0 at the
    start of rotation (as write_torque_csv). Empty when the case has no per-type meshes."""
    path = os.path.join(case_dir, "torque_types.txt")
    if not os.path.exists(path):
        return {}
    dt, n, start = meta["dt"], meta["torque_steps"], meta["rotation_start_step"]
    types, out = None, {}
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                cols = line[1:].split()
                if cols and cols[0] == "TimeStep":
                    # f_shell<k>[5] -> k
                    types = [int(c[len("f_shell"):c.index("[")]) for c in cols[1:]]
                continue
            v = line.split()
            if not v or types is None:
                continue
            t = (int(v[0]) - start - 0.5 * n) * dt
            for k, val in zip(types, v[1:]):
                out.setdefault(k, []).append((t, -float(val)))
    return out


def mean_power(series, omega, t_begin, t_end, period):
    """-mean(T) * omega over t_begin < t <= t_end (series of (t, drive torque)), with the
    standard error of one-revolution block means (as peptflow's measured power)."""
    rows = [(t, tq) for t, tq in series if t_begin < t <= t_end]
    if not rows:
        return float("nan"), float("nan")
    blocks = {}
    for t, tq in rows:
        blocks.setdefault(int((t - t_begin) / period), []).append(tq)
    full = max(len(b) for b in blocks.values())
    means = [sum(b) / len(b) for _, b in sorted(blocks.items()) if len(b) >= 0.9 * full]
    p = omega * sum(tq for _, tq in rows) / len(rows)
    if len(means) < 2:
        return p, float("nan")
    m = sum(means) / len(means)
    se = math.sqrt(sum((x - m) ** 2 for x in means) / (len(means) - 1) / len(means))
    return p, omega * se


def dem_class_powers(case_dir, meta, measured):
    """{type: (P_k, se_k)}: each class's share of the DEM shell power over the measured span
    (whole revolutions), and the sum check against the total."""
    series = class_torque_series(case_dir, meta)
    omega, period = meta["omega_rad_s"], meta["period_s"]
    t0, t1 = measured["t_begin_s"], measured["t_end_s"]
    return {k: mean_power(v, omega, t0, t1, period) for k, v in series.items()}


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
    ap.add_argument("--skip-vpept", action="store_true",
                    help="all beads only (no virtual PEPT, no single tracers)")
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
        if args.skip_vpept:
            runs = {"all": runs["all"]}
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
        meas = case["runs"]["all"]["summary"]["measured"]
        dem = dem_class_powers(case_dir, meta, meas)
        case["dem_classes"] = {names[k]: v for k, v in dem.items()}
        if dem:
            total = sum(v[0] for v in dem.values())
            print("%s: class shell powers %s sum to %.6f W, measured %.6f W (%.2e relative)" %
                  (case["case"], ", ".join("%s %.4f" % (names[k], v[0]) for k, v in
                                            sorted(dem.items())),
                   total, meas["net_power_W"], total / meas["net_power_W"] - 1), file=sys.stderr)
        results.append(case)
    write_tables(results, args.out)
    return 0


def fmt_pe(p, e):
    return "%.3f ± %.3f" % (p, e)


def table_rows(case):
    """Rows of the validation table of one case: per estimator and data set the total and,
    where the case logged per-type torques, each class against its share of the shell power."""
    meta = case["meta"]
    meas = case["runs"]["all"]["summary"]["measured"]
    dem = dict(case.get("dem_classes", {}))
    dem["total"] = (meas["net_power_W"], meas["stderr_W"])
    singles = [k for k in case["runs"] if k.startswith("single_")]
    ntracers = sum(len(v) for v in case["tracers"].values())
    rows = []

    def row(est, label, cls, p, e, agrees, tracers):
        d, de = dem[cls]
        if agrees is None:
            agrees = abs(p - d) < 2 * math.hypot(e, de)
        rows.append(dict(case=case["case"], speed_frac=meta["speed"],
                         speed_rpm=meta["speed_rpm"], estimator=est, data=label, **{"class": cls},
                         dem_W=d, dem_se_W=de, power_W=p, stderr_W=e, ratio=p / d,
                         agrees=agrees, tracers=tracers))

    for est in ESTIMATORS:
        for key, label in (("all", "all particles"), ("vpept", "virtual PEPT (pooled)")):
            if key not in case["runs"]:
                continue
            e = case["runs"][key]["summary"]["estimators"][est]
            if not e.get("computed", True):
                continue
            nt = ntracers if key == "vpept" else 0
            row(est, label, "total", e["power_W"], e["stderr_W"], e["agrees"], nt)
            for cls, pc in sorted(e.get("per_class", {}).items()):
                if cls in dem:
                    row(est, label, cls, pc["power_W"], pc["stderr_W"], None, nt)
        vals = [case["runs"][k]["summary"]["estimators"][est]["power_W"] for k in singles]
        if len(vals) >= 2:
            m = sum(vals) / len(vals)
            sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1))
            row(est, "single tracer per class (mean, sd of %d)" % len(vals), "total", m, sd,
                None, len(vals))
    return rows


def case_section(case, rows):
    meta = case["meta"]
    s = case["runs"]["all"]["summary"]
    meas = s["measured"]
    reg = s.get("regime", {})
    md = ["## %s: %.0f%% of critical speed (%.2f rpm)" %
          (case["case"], 100 * meta["speed"], meta["speed_rpm"]), ""]
    md.append("Mill D = %g m, slice %g mm%s, friction %g, restitution %g. DEM shell power %s W "
              "over %d revolutions; charge %.3f kg; regime %s; Froude number %.3f; LIGGGHTS "
              "wall time %s s." %
              (meta["D"], 1000 * meta["L"],
               " closed by end walls" if int(meta.get("end_walls", 0)) else " (periodic)",
               meta["friction"], meta["restitution"],
               fmt_pe(meas["net_power_W"], meas["stderr_W"]), meas["revolutions"],
               sum(case["mass"].values()), "/".join(reg.get("mellmann", ["?"])),
               reg.get("froude", float("nan")), case["wall"]))
    md += ["", "| estimator | data | power (W) | ratio to DEM | agrees |", "|---|---|---:|---:|---|"]
    for r in rows:
        if r["class"] == "total":
            md.append("| %s | %s | %s | %.3f | %s |" %
                      (r["estimator"], r["data"], fmt_pe(r["power_W"], r["stderr_W"]),
                       r["ratio"], "yes" if r["agrees"] else "no"))
    classes = sorted(case.get("dem_classes", {}))
    if classes:
        md += ["", "Per class: each class's DEM shell power is the torque of its beads on its own "
               "copy of the shell mesh (shell, lifters, end walls), −T_k ω.", "",
               "| class | DEM shell power (W) | share | estimator | all beads (W) | ratio | "
               "virtual PEPT (W) | ratio |", "|---|---:|---:|---|---:|---:|---:|---:|"]
        total = case["dem_classes"]
        tsum = sum(v[0] for v in total.values())
        for cls in classes:
            for est in ESTIMATORS:
                cells = []
                for label in ("all particles", "virtual PEPT (pooled)"):
                    r = [x for x in rows if x["class"] == cls and x["estimator"] == est and
                         x["data"] == label]
                    cells += (["%s" % fmt_pe(r[0]["power_W"], r[0]["stderr_W"]),
                               "%.3f%s" % (r[0]["ratio"], " ✓" if r[0]["agrees"] else "")]
                              if r else ["—", "—"])
                md.append("| %s | %s | %.3f | %s | %s |" %
                          (cls, fmt_pe(*total[cls]), total[cls][0] / tsum, est, " | ".join(cells)))
    md.append("")
    return md


def write_tables(results, out):
    rows = []
    for case in results:
        rows += table_rows(case)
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
          "the simulated camera, reconstruction and tracking). 'agrees' (✓): within 2 combined "
          "standard errors.", ""]
    for case in results:
        md += case_section(case, [r for r in rows if r["case"] == case["case"]])
    md.append("## Summary: mean |ratio − 1| over the cases")
    md.append("")
    md.append("| estimator | class | all particles | virtual PEPT (pooled) |")
    md.append("|---|---|---:|---:|")
    for est in ESTIMATORS:
        for cls in ["total"] + sorted({r["class"] for r in rows} - {"total"}):
            cells = []
            for label in ("all particles", "virtual PEPT (pooled)"):
                v = [abs(r["ratio"] - 1) for r in rows if r["estimator"] == est and
                     r["data"] == label and r["class"] == cls]
                cells.append("%.3f" % (sum(v) / len(v)) if v else "—")
            md.append("| %s | %s | %s | %s |" % (est, cls, cells[0], cells[1]))
    md.append("")
    tmp = out + ".md.tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(md))
    os.replace(tmp, out + ".md")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
