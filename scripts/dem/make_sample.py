#!/usr/bin/env python3
"""Cuts a compact DEM sample (a few MB) out of a LIGGGHTS lab-mill case for data-samples/.

    make_sample.py CASE_DIR OUT_DIR [--begin S] [--frame-every S] [--tracers-per-class N]
                   [--experiment]

From CASE_DIR (scripts/dem/run_case.sh --preset lab, so with dump.mill, tracers.mill,
torque.txt and case.json) it writes into OUT_DIR:

  dump.mill     every bead at steps --frame-every apart from --begin s after the start of
                rotation (dump custom: id type radius x y z vx vy vz, SI), positions
                rounded to 1 µm and velocities to 0.1 mm/s;
  tracers.mill  the first --tracers-per-class virtual-PEPT candidates of each class, every
                tracer step (1 ms) over the same span, same rounding;
  torque.csv    time_s, torque_Nm: the torque the drive supplies, -T_y, from --begin on
                (t = 0 at the start of rotation);
  case.json     the case's parameters (dt, rotation_start_step, omega, ...);
  experiment.ini (with --experiment) the experiment file for `peptflow power`: the mill of
                case.json in the DEM frame, one class per atom type (its mass from the beads
                of the first kept frame) whose kept tracers go through virtual PEPT, the
                torque log, and the span from --begin over the whole revolutions the
                tracers cover, one standard-error block a revolution.

The rounding (1 µm, 0.1 mm/s) is far below what any estimator resolves. The DEM frame and
units are those of docs/dem.md. Only the Python standard library is used.
"""

import argparse
import json
import math
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from validate import write_torque_csv  # noqa: E402  (the same conversion as the validation)


def steps(path):
    """Yields (timestep, header lines, columns, rows as lists of strings) of a dump."""
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                return
            if not line.startswith("ITEM: TIMESTEP"):
                raise SystemExit("make_sample.py: %s: expected ITEM: TIMESTEP, got %r" % (path, line))
            step = int(f.readline())
            head = [line, "%d\n" % step]
            head.append(f.readline())  # ITEM: NUMBER OF ATOMS
            n = int(f.readline())
            bounds = [f.readline() for _ in range(4)]
            cols_line = f.readline()
            rows = [f.readline().split() for _ in range(n)]
            yield step, bounds, cols_line, rows


def rounded(cols, row):
    out = []
    for c, v in zip(cols, row):
        if c in ("id", "type"):
            out.append(v)
        elif c == "radius":
            out.append("%.6g" % float(v))
        elif c in ("x", "y", "z"):
            out.append("%.6f" % float(v))
        else:
            out.append("%.4f" % float(v))
    return " ".join(out)


def write_steps(src, dst, keep_step, keep_row):
    tmp = dst + ".tmp"
    frames = 0
    with open(tmp, "w") as out:
        for step, bounds, cols_line, rows in steps(src):
            if not keep_step(step):
                continue
            cols = cols_line.split()[2:]
            iid = cols.index("id")
            kept = [r for r in rows if keep_row(int(r[iid]))]
            out.write("ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\n" % (step, len(kept)))
            out.writelines(bounds)
            out.write("ITEM: ATOMS %s\n" % " ".join(cols))
            for r in kept:
                out.write(rounded(cols, r) + "\n")
            frames += 1
    os.replace(tmp, dst)
    return frames


EXPERIMENT = """# Virtual PEPT of a LIGGGHTS mill, made by scripts/dem/make_sample.py from case.json (the DEM
# frame of docs/dem.md: axis +y through the origin, gravity -z, SI dumps).

[mill]
centre = 0,{cy:.9g},0
axis = 0,1,0
up = 0,0,1
diameter = {diameter:.9g}
length = {length:.9g}
speed = {rpm:.9g}
rotation = ccw

[charge]
bulk_density = {bulk:.9g}
{classes}
[virtual_pept]
seed = 1

[measurement]
torque_log = torque.csv
empty_torque = 0
revolutions_per_block = 1

[grid]
kind = polar
nr = 15
ntheta = 36

[blocks]
count = {blocks}

[time]
begin = {begin:.9g}
end = {end:.9g}
"""

CLASS = """
[class]
name = {name}
diameter = {diameter:.9g}
mass = {mass:.9g}
data = tracers.mill
select_type = {type}
dem_dt_s = {dt:.9g}
dem_step_origin = {origin}
tracer_ids = {ids}
virtual_pept = true
"""


def write_experiment(args, meta, first, tracers):
    """experiment.ini: classes by atom type, masses from the first kept frame of the case."""
    _, _, cols_line, rows = next(s for s in steps(os.path.join(args.case, "dump.mill"))
                                 if s[0] >= first)
    cols = cols_line.split()[2:]
    it, ir = cols.index("type"), cols.index("radius")
    mass = {}
    for r in rows:
        t = int(r[it])
        rho = meta["densities"][t - 1]
        mass[t] = mass.get(t, 0.0) + 4.0 / 3.0 * math.pi * float(r[ir]) ** 3 * rho
    last = None
    for step, _, _, _ in steps(os.path.join(args.out, "tracers.mill")):
        last = step
    dt, start = meta["dt"], meta["rotation_start_step"]
    with open(os.path.join(args.out, "torque.csv")) as f:
        times = [float(line.split(",")[0]) for line in f.readlines()[1:]]
    torque_start, torque_end = times[0], times[-1]
    covered = min((last - start) * dt, torque_end) - torque_start
    # One torque sample interval beyond the whole revolutions, so that the log's samples (means
    # over torque_every windows) cover each of them.
    margin = meta.get("torque_every", 0.0)
    revolutions = int(math.floor((covered - margin) / meta["period_s"] + 1e-9))
    if revolutions < 1:
        raise SystemExit("make_sample.py: the tracers cover %.3f s after --begin, less than one"
                         " revolution (%.3f s)" % (covered, meta["period_s"]))
    classes = "".join(CLASS.format(
        name="%gmm" % (meta["diameters"][t - 1] * 1000), diameter=meta["diameters"][t - 1] * 1000,
        mass=mass[t], type=t, dt=dt, origin=start, ids=",".join(str(i) for i in ids))
        for t, ids in sorted(tracers.items()))
    text = EXPERIMENT.format(
        cy=meta["L"] * 500, diameter=meta["D"] * 1000, length=meta["L"] * 1000,
        rpm=meta["speed_rpm"], bulk=meta["densities"][0] * meta["bulk_fraction"],
        classes=classes, blocks=revolutions, begin=args.begin,
        end=torque_start + revolutions * meta["period_s"] + margin)
    tmp = os.path.join(args.out, "experiment.ini.tmp")
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, os.path.join(args.out, "experiment.ini"))


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("case")
    ap.add_argument("out")
    ap.add_argument("--begin", type=float, default=1.5, help="s after the start of rotation")
    ap.add_argument("--frame-every", type=float, default=0.4, help="s between kept bead frames")
    ap.add_argument("--tracers-per-class", type=int, default=3)
    ap.add_argument("--experiment", action="store_true", help="also write experiment.ini")
    args = ap.parse_args(argv)
    with open(os.path.join(args.case, "case.json")) as f:
        meta = json.load(f)
    dt, start = meta["dt"], meta["rotation_start_step"]
    first = start + int(round(args.begin / dt))
    every = max(1, int(round(args.frame_every / dt)))
    os.makedirs(args.out, exist_ok=True)

    n = write_steps(os.path.join(args.case, "dump.mill"), os.path.join(args.out, "dump.mill"),
                    lambda s: s >= first and (s - first) % every == 0, lambda i: True)
    # The candidates of each class, in id order, from the first step of tracers.mill.
    _, _, cols_line, rows = next(steps(os.path.join(args.case, "tracers.mill")))
    cols = cols_line.split()[2:]
    by_type = {}
    for r in rows:
        by_type.setdefault(int(r[cols.index("type")]), []).append(int(r[cols.index("id")]))
    keep = set()
    tracers = {}
    for t, ids in sorted(by_type.items()):
        tracers[t] = sorted(ids)[: args.tracers_per_class]
        keep.update(tracers[t])
    m = write_steps(os.path.join(args.case, "tracers.mill"), os.path.join(args.out, "tracers.mill"),
                    lambda s: s >= first, lambda i: i in keep)

    write_torque_csv(args.case, meta, os.path.join(args.out, "torque.csv"), t_min=args.begin)
    shutil.copyfile(os.path.join(args.case, "case.json"), os.path.join(args.out, "case.json"))
    if args.experiment:
        write_experiment(args, meta, first, tracers)
    print("make_sample.py: %s: %d bead frames, %d tracer steps of %d tracers (%s)" %
          (args.out, n, m, len(keep), ",".join(str(i) for i in sorted(keep))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
