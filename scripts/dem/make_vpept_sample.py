#!/usr/bin/env python3
"""Cuts a compact virtual-PEPT DEM sample with its all-bead truth out of a long LIGGGHTS run.

    make_vpept_sample.py CASE_DIR OUT_DIR --peptflow CLI [--tracers-per-class N]
                         [--begin S] [--lor-rate HZ]

From CASE_DIR (scripts/dem/run_case.sh --preset small: dump.mill of every bead every 10 ms,
torque.txt, torque_types.txt, case.json) it writes into OUT_DIR:

  tracers.mill    N beads of each class (ids evenly spaced through the class's sorted ids,
                  chosen before any result is seen), every dump step (10 ms) from --begin s
                  after the start of rotation to the end of the run; columns id type x y z
                  vx vy vz (SI), positions rounded to 0.1 mm and velocities to 1 mm/s (the
                  virtual camera resolves millimetres; 10 ms steps change the virtual-PEPT
                  estimators by < 1 % against the run's 1 ms tracer dump, docs/dem.md);
  torque.csv      time_s, torque_Nm: the drive torque -T_y, 1 ms block means, from --begin;
  case.json       the case's parameters;
  experiment.ini  the N beads of each class through virtual PEPT (camera at --lor-rate LoRs/s,
                  enough locations for the velocity window of 1/20 revolution), the torque
                  log, the span from --begin to the end of the run (the chain uses its whole
                  revolutions);
  truth.csv       what the sample cannot hold, computed here from the raw run with CLI
                  (`peptflow power`) over the same whole revolutions:
                    dem_shell       the DEM shell power, total and per class (the torque of
                                    each class's contacts on its own copy of the shell mesh)
                    all_beads       every estimator, total and per class, from every bead of
                                    the 10 ms dump with its own velocity (the all-bead truth)
                    same_beads      every estimator from the exact DEM paths and velocities
                                    of the sample's beads, from the raw dump (unrounded)
                  columns: source,estimator,class,power_W,stderr_W (stderr: the chain's).

Only the Python standard library is used; the all-bead run reads the whole dump (about a
minute for small70).
"""

import argparse
import csv
import json
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_sample import steps  # noqa: E402
from validate import (class_contents, dem_class_powers, experiment_ini,  # noqa: E402
                      run_power, write_torque_csv)

ESTIMATORS = ("cellwise_all", "cellwise_rising", "cellwise_en_masse", "lever_arm", "energy")


def choose_beads(case_dir, n):
    """{type: n ids evenly spaced through the type's sorted ids in the first dump step}."""
    _, _, cols_line, rows = next(steps(os.path.join(case_dir, "dump.mill")))
    cols = cols_line.split()[2:]
    iid, it = cols.index("id"), cols.index("type")
    by_type = {}
    for r in rows:
        by_type.setdefault(int(r[it]), []).append(int(r[iid]))
    out = {}
    for t, ids in sorted(by_type.items()):
        ids.sort()
        if n > len(ids):
            raise SystemExit("make_vpept_sample.py: type %d has %d beads, fewer than %d" %
                             (t, len(ids), n))
        out[t] = [ids[int((j + 0.5) * len(ids) / n)] for j in range(n)]
    return out


def write_tracers(case_dir, out_path, first_step, keep):
    """tracers.mill: the kept beads of every dump step from first_step on, rounded."""
    tmp = out_path + ".tmp"
    frames = 0
    with open(tmp, "w") as out:
        for step, bounds, cols_line, rows in steps(os.path.join(case_dir, "dump.mill")):
            if step < first_step:
                continue
            cols = cols_line.split()[2:]
            ix = [cols.index(c) for c in ("id", "type", "x", "y", "z", "vx", "vy", "vz")]
            kept = [r for r in rows if int(r[ix[0]]) in keep]
            out.write("ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\n" % (step, len(kept)))
            out.writelines(bounds)
            out.write("ITEM: ATOMS id type x y z vx vy vz\n")
            for r in kept:
                v = [float(r[i]) for i in ix[2:]]
                out.write("%s %s %.4f %.4f %.4f %.3f %.3f %.3f\n" %
                          (r[ix[0]], r[ix[1]], *v))
            frames += 1
    os.replace(tmp, out_path)
    return frames


def estimator_rows(summary_dir, source):
    rows = []
    with open(os.path.join(summary_dir, "estimators.csv")) as f:
        for r in csv.DictReader(f):
            if r["estimator"] in ESTIMATORS:
                rows.append((source, r["estimator"], r["class"], float(r["power_W"]),
                             float(r["stderr_W"] or "nan")))
    return rows


HEADER = """# Virtual PEPT of {n} beads per size class of a LIGGGHTS mill over {revs} whole revolutions,
# made by scripts/dem/make_vpept_sample.py from the run of README.md (0.2 m mill, end walls,
# 70 % of critical speed). DEM frame: mill axis +y through the origin, gravity -z, the shell
# turns +omega about +y (ccw); lengths in the dumps are m. truth.csv holds the all-bead values.
"""

CAMERA = """
[virtual_pept]
seed = 1
# LoRs per second with the tracer at the centre of the field of view. At the default 10,000
# the camera gives 40 locations/s, fewer than the 5 per 1/20 revolution (45 ms) the velocity
# window needs: velocities are then smoothed over 40 degrees of rotation and the velocity sums
# read 2-15 % below the same beads' exact paths (docs/dem.md). A stronger tracer or a more
# sensitive camera: {rate:g} (150 locations/s, 6-7 in the window).
lor_rate_per_s = {rate:g}
"""


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("case")
    ap.add_argument("out")
    ap.add_argument("--peptflow", required=True, help="the peptflow CLI (for truth.csv)")
    ap.add_argument("--tracers-per-class", type=int, default=30)
    ap.add_argument("--begin", type=float, default=1.0, help="s after the start of rotation")
    ap.add_argument("--lor-rate", type=float, default=30000.0)
    args = ap.parse_args(argv)
    case = os.path.abspath(args.case)
    with open(os.path.join(case, "case.json")) as f:
        meta = json.load(f)
    os.makedirs(args.out, exist_ok=True)
    dt, start = meta["dt"], meta["rotation_start_step"]
    beads = choose_beads(case, args.tracers_per_class)
    keep = {i for ids in beads.values() for i in ids}
    frames = write_tracers(case, os.path.join(args.out, "tracers.mill"),
                           start + int(round(args.begin / dt)), keep)
    write_torque_csv(case, meta, os.path.join(args.out, "torque.csv"), t_min=args.begin)
    shutil.copyfile(os.path.join(case, "case.json"), os.path.join(args.out, "case.json"))

    mass, diam, _ = class_contents(case, meta)
    names = {t: "%gmm" % diam[t] for t in beads}
    revs = int((meta["rotate"] - args.begin) / meta["period_s"] + 1e-9)
    classes = [{"name": names[t], "type": t, "data": "tracers.mill", "tracer_ids": beads[t]}
               for t in sorted(beads)]
    text = experiment_ini(meta, mass, diam, classes, args.begin, "")
    text = HEADER.format(n=args.tracers_per_class, revs=revs) + text.split("\n", 3)[3]
    text += CAMERA.format(rate=args.lor_rate)
    tmp = os.path.join(args.out, "experiment.ini.tmp")
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, os.path.join(args.out, "experiment.ini"))

    rows = []
    with tempfile.TemporaryDirectory() as work:
        # All beads of the raw dump (paths absolute: the files stay in CASE_DIR).
        all_classes = [{"name": names[t], "type": t, "data": os.path.join(case, "dump.mill")}
                       for t in sorted(beads)]
        all_ini = os.path.join(work, "all.ini")
        with open(all_ini, "w") as f:
            f.write(experiment_ini(meta, mass, diam, all_classes, args.begin, "all beads")
                    .replace("= torque.csv", "= " + os.path.abspath(
                        os.path.join(args.out, "torque.csv"))))
        summary, _ = run_power(args.peptflow, all_ini, os.path.join(work, "all"))
        measured = summary["measured"]
        rows.append(("dem_shell", "measured", "total", measured["net_power_W"],
                     measured["stderr_W"]))
        for t, (p, se) in sorted(dem_class_powers(case, meta, measured).items()):
            rows.append(("dem_shell", "measured", names[t], p, se))
        rows += estimator_rows(os.path.join(work, "all"), "all_beads")
        # The sample's beads from the raw dump (unrounded): the test's exact paths from
        # tracers.mill must give the same to the rounding.
        exact_ini = os.path.join(work, "same.ini")
        with open(exact_ini, "w") as f:
            f.write(text.replace("virtual_pept = true", "virtual_pept = false")
                    .replace("= tracers.mill", "= " + os.path.join(case, "dump.mill"))
                    .replace("= torque.csv", "= " + os.path.abspath(
                        os.path.join(args.out, "torque.csv"))))
        run_power(args.peptflow, exact_ini, os.path.join(work, "same"))
        rows += estimator_rows(os.path.join(work, "same"), "same_beads")
    tmp = os.path.join(args.out, "truth.csv.tmp")
    with open(tmp, "w") as f:
        f.write("source,estimator,class,power_W,stderr_W\n")
        for r in rows:
            f.write("%s,%s,%s,%.6g,%.3g\n" % r)
    os.replace(tmp, os.path.join(args.out, "truth.csv"))
    print("make_vpept_sample.py: %s: %d frames of %d beads (%s per class), %d revolutions; "
          "DEM shell power %.4f W" % (args.out, frames, len(keep), args.tracers_per_class, revs,
                                      measured["net_power_W"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
