#!/usr/bin/env python3
"""Writes a LIGGGHTS laboratory-mill case: the shell mesh (ASCII STL) and the case files
that scripts/dem/in.mill includes.

Frame (LIGGGHTS SI units, metres): the mill axis is +y through the origin; the slice spans
0 <= y <= L and is periodic along y; gravity is -z. The shell turns about +y with angular
speed omega = 2*pi/P > 0 (right-hand rule), so the bottom of the shell moves towards -x and
the charge rises on the -x side. The charge's torque on the shell about +y is then negative: shell power
= -T_y * omega > 0.

Only the Python standard library is used.

    make_case.py --preset tiny --out CASE_DIR [--set key=value ...]

writes CASE_DIR/shell.stl, CASE_DIR/case_vars.in, CASE_DIR/case_classes.in and
CASE_DIR/case.json (every parameter, for readers of the dumps: dt, the time the rotation
starts, omega).
"""

import argparse
import json
import math
import os
import sys

G = 9.81  # m/s^2

# Presets. Diameters in m; mass fractions sum to 1. E is reduced (1e7 Pa) to allow a time
# step of 2e-5 s (about 16% of the Rayleigh time of the smallest bead).
PRESETS = {
    # A few hundred beads in a 0.1 m mill: runs end to end in well under a minute.
    "tiny": dict(D=0.10, L=0.012, lifters=4, lifter_h=0.006, lifter_w=0.006,
                 diameters=[0.004, 0.006], densities=[2500.0, 2500.0], fractions=[0.5, 0.5],
                 fill=0.30, speed=0.70, dt=2e-5, settle=0.30, rotate=1.20,
                 dump_every=0.02, torque_every=0.005, segments=48,
                 tracer_stride=0, tracer_every=0.001, end_walls=0, check_forces=1),
    # The laboratory mill of DEM-NOTES: 0.3 m, 25 mm slice, 3/4/5 mm glass, ~12k beads.
    "lab": dict(D=0.30, L=0.025, lifters=6, lifter_h=0.010, lifter_w=0.010,
                diameters=[0.003, 0.004, 0.005], densities=[2500.0, 2500.0, 2500.0],
                fractions=[1 / 3, 1 / 3, 1 / 3], fill=0.30, speed=0.70, dt=2e-5,
                settle=0.80, rotate=5.0, dump_every=0.0025, torque_every=0.001,
                segments=120, tracer_stride=200, tracer_every=0.001, end_walls=0,
                check_forces=0),
    # A smaller laboratory mill (0.2 m, 15 mm slice closed by end walls, 7 mm lifters, the
    # same 3/4/5 mm glass, ~3,300 beads): cheap enough for tens of revolutions on one core.
    "small": dict(D=0.20, L=0.015, lifters=6, lifter_h=0.007, lifter_w=0.007,
                  diameters=[0.003, 0.004, 0.005], densities=[2500.0, 2500.0, 2500.0],
                  fractions=[1 / 3, 1 / 3, 1 / 3], fill=0.30, speed=0.70, dt=2e-5,
                  settle=0.60, rotate=19.0, dump_every=0.01, torque_every=0.001,
                  segments=96, tracer_stride=50, tracer_every=0.001, end_walls=1,
                  check_forces=0),
}
# grid: the MPI processor grid (LIGGGHTS `processors`), e.g. 2x1x1 to cut the mill at x = 0
# (the default lets LIGGGHTS choose; for a mill it cuts along z, which leaves the upper rank
# almost without beads).
COMMON = dict(E=1e7, poisson=0.25, restitution=0.85, friction=0.4, bulk_fraction=0.6,
              grid="*x1x*")
# LIGGGHTS wants primes > 10000 as seeds; fixed ones make every run of a case identical.
SEEDS = [15485863, 15485867, 32452843, 32452867, 49979687, 49979693, 67867967, 67867979,
         86028121, 86028157, 104395301]


def stl_facet(out, a, b, c):
    ux, uy, uz = (b[i] - a[i] for i in range(3))
    vx, vy, vz = (c[i] - a[i] for i in range(3))
    n = (uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx)
    norm = math.sqrt(sum(k * k for k in n)) or 1.0
    out.append("  facet normal %.6e %.6e %.6e\n    outer loop\n" % tuple(k / norm for k in n))
    for p in (a, b, c):
        out.append("      vertex %.9e %.9e %.9e\n" % p)
    out.append("    endloop\n  endfacet\n")


def quad(out, a, b, c, d):
    stl_facet(out, a, b, c)
    stl_facet(out, a, c, d)


def write_end_walls(out, half, L):
    """End walls: the planes y = 0 and y = L (normals into the slice) as squares of half-side
    `half` > R, two triangles each: large elements keep the mesh neighbour lists short (a
    disc of many small triangles doubled the cost per bead-step); the corners outside the
    shell are never touched."""
    for y, flip in ((0.0, False), (L, True)):
        q = [(-half, y, -half), (-half, y, half), (half, y, half), (half, y, -half)]
        quad(out, *(q[::-1] if flip else q))


def write_stl(path, R, L, segments, lifters, h, w, end_walls=0.0):
    """Cylinder x^2 + z^2 = R^2, 0 <= y <= L, normals facing the axis; plus `lifters` square
    bars (height h radially, width w), equally spaced, spanning the slice; with end_walls,
    plane end walls of half-side end_walls (> R) closing the slice at both ends (they turn
    with the shell: one mesh, so their torque is the shell's)."""
    out = ["solid shell\n"]
    if end_walls:
        write_end_walls(out, end_walls, L)
    for k in range(segments):
        a0 = 2 * math.pi * k / segments
        a1 = 2 * math.pi * (k + 1) / segments
        p0 = (R * math.cos(a0), 0.0, R * math.sin(a0))
        p1 = (R * math.cos(a1), 0.0, R * math.sin(a1))
        quad(out, p0, (p0[0], L, p0[2]), (p1[0], L, p1[2]), p1)
    for k in range(lifters):
        phi = 2 * math.pi * k / max(lifters, 1) + math.pi / 2
        ex, ez = math.cos(phi), math.sin(phi)  # radial unit vector
        tx, tz = -ez, ex  # tangential unit vector
        # The bar's sides start a little outside the shell so no gap opens at the chords.
        r_out, r_in = R + 0.2 * h, R - h
        def pt(r, s, y):
            return (r * ex + s * tx, y, r * ez + s * tz)
        hw = w / 2
        for s in (-hw, hw):  # the two sides
            quad(out, pt(r_out, s, 0.0), pt(r_in, s, 0.0), pt(r_in, s, L), pt(r_out, s, L))
        quad(out, pt(r_in, -hw, 0.0), pt(r_in, hw, 0.0), pt(r_in, hw, L), pt(r_in, -hw, L))
    out.append("endsolid shell\n")
    with open(path, "w") as f:
        f.write("".join(out))


def write_walls(path, ntypes, check_forces=False):
    """The rotating walls as one copy of shell.stl per bead type: mesh shell<k> touches only
    the beads of type k (wall/gran on group t<k>), so f_shell<k>[4..6] is class k's torque on
    the shell about the origin, integrated at the contact points. Contacts are per particle,
    so the physics is that of one wall for all beads. The totals (v_Fx .. v_Tz) are the sums
    over the types. With check_forces, the wall also stores each bead's wall force
    (store_force) and force_check.txt logs, per type, the mesh's force (x, z) beside minus the
    sum of the wall forces on that type's beads: the same contacts seen from the other side."""
    c = ["# Generated by scripts/dem/make_case.py: per-type shell meshes (after settling).\n"]
    for k in range(1, ntypes + 1):
        c.append("group t%d type %d\n" % (k, k))
        c.append("fix shell%d t%d mesh/surface/stress file shell.stl type 1 "
                 "reference_point 0.0 0.0 0.0\n" % (k, k))
        c.append("fix spin%d all move/mesh mesh shell%d rotate origin 0.0 0.0 0.0 "
                 "axis 0.0 1.0 0.0 period ${period}\n" % (k, k))
    c.append("fix walls all wall/gran model hertz tangential history mesh n_meshes %d meshes %s%s\n"
             % (ntypes, " ".join("shell%d" % k for k in range(1, ntypes + 1)),
                " store_force yes" if check_forces else ""))
    if check_forces:
        cols = []
        for k in range(1, ntypes + 1):
            c.append("compute fw%d t%d reduce sum f_force_walls[1] f_force_walls[3]\n" % (k, k))
            c.append("variable fxa%d equal -c_fw%d[1]\n" % (k, k))
            c.append("variable fza%d equal -c_fw%d[2]\n" % (k, k))
            cols += ["f_shell%d[1]" % k, "v_fxa%d" % k, "f_shell%d[3]" % k, "v_fza%d" % k]
        c.append("fix fchk all ave/time 1 ${torque_steps} ${torque_steps} %s file force_check.txt\n"
                 % " ".join(cols))
    for j, name in enumerate(["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"]):
        c.append("variable %s equal %s\n" % (
            name, "+".join("f_shell%d[%d]" % (k, j + 1) for k in range(1, ntypes + 1))))
    c.append("fix tq all ave/time 1 ${torque_steps} ${torque_steps} v_Fx v_Fy v_Fz v_Tx v_Ty "
             "v_Tz file torque.txt\n")
    c.append("fix tqk all ave/time 1 ${torque_steps} ${torque_steps} %s file torque_types.txt\n"
             % " ".join("f_shell%d[5]" % k for k in range(1, ntypes + 1)))
    with open(path, "w") as f:
        f.write("".join(c))


def parse_list(text):
    return [float(v) for v in text.split(",")]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", choices=sorted(PRESETS), default="tiny")
    ap.add_argument("--out", required=True)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a parameter, e.g. rotate=0.2 or diameters=0.003,0.005")
    args = ap.parse_args(argv)

    p = dict(COMMON)
    p.update(PRESETS[args.preset])
    p["preset"] = args.preset
    for item in args.set:
        if "=" not in item:
            ap.error("--set expects KEY=VALUE, got %r" % item)
        k, v = item.split("=", 1)
        if k not in p or k == "preset":
            ap.error("unknown parameter %r (known: %s)" % (k, ", ".join(sorted(p))))
        p[k] = parse_list(v) if isinstance(p[k], list) else type(p[k])(float(v)) \
            if isinstance(p[k], (int, float)) else v
    n = len(p["diameters"])
    if not (len(p["densities"]) == n and len(p["fractions"]) == n and n >= 1):
        ap.error("diameters, densities and fractions need the same length")
    if n + 2 > len(SEEDS):
        ap.error("at most %d bead classes" % (len(SEEDS) - 2))
    if abs(sum(p["fractions"]) - 1.0) > 1e-6:
        ap.error("fractions must sum to 1")

    R = p["D"] / 2
    dmax = max(p["diameters"])
    # Critical speed for the centre of a bead touching the shell: omega_c = sqrt(2 g / (D - d)).
    omega_c = math.sqrt(2 * G / (p["D"] - dmax))
    omega = p["speed"] * omega_c
    period = 2 * math.pi / omega
    dt = p["dt"]
    settle_steps = int(round(p["settle"] / dt))
    rotate_steps = int(round(p["rotate"] / dt))
    dump_steps = max(1, int(round(p["dump_every"] / dt)))
    torque_steps = max(1, int(round(p["torque_every"] / dt)))
    # Every tracer_stride-th bead (id % stride == 1; fix insert/pack numbers the beads class
    # by class, so a stride samples every class in proportion to its bead count) is also
    # dumped every tracer_every into tracers.mill: the candidates for virtual PEPT tracers.
    tracer_stride = int(p["tracer_stride"])
    tracer_steps = max(1, int(round(p["tracer_every"] / dt)))
    # Mass of the charge: fill fraction of the slice volume at the bulk solid fraction.
    rho_mean = sum(f * r for f, r in zip(p["fractions"], p["densities"]))
    mass = p["fill"] * math.pi * R * R * p["L"] * p["bulk_fraction"] * rho_mean
    lifters = int(p["lifters"])
    r_insert = R - (p["lifter_h"] if lifters else 0.0) - 0.5 * dmax - 1e-4
    margin = 0.2 * p["lifter_h"] + 2 * dmax

    os.makedirs(args.out, exist_ok=True)
    end_walls = bool(int(p["end_walls"]))
    write_stl(os.path.join(args.out, "shell.stl"), R, p["L"], int(p["segments"]), lifters,
              p["lifter_h"], p["lifter_w"], (R + 0.2 * p["lifter_h"] + 0.5 * dmax) if end_walls else 0.0)
    write_walls(os.path.join(args.out, "case_walls.in"), n, bool(int(p["check_forces"])))

    seeds = iter(SEEDS)
    v = []
    v.append("# Generated by scripts/dem/make_case.py --preset %s; SI units.\n" % args.preset)
    # With end walls the slice is closed (boundary f along y, the box a little longer than
    # the slice); without, it is periodic over exactly 0 <= y <= L.
    y_margin = dmax if end_walls else 0.0
    v.append("variable ybc string %s\n" % ("f" if end_walls else "p"))
    grid = str(p["grid"]).split("x")
    if len(grid) != 3 or not all(g == "*" or g.isdigit() for g in grid):
        ap.error("grid must be NXxNYxNZ (numbers or *), got %r" % p["grid"])
    for axis, g in zip("xyz", grid):
        v.append("variable grid_%s string %s\n" % (axis, g))
    for name, val in [("R", R), ("L", p["L"]), ("box", R + margin), ("dt", dt),
                      ("ylo", -y_margin), ("yhi", p["L"] + y_margin),
                      ("y_insert_lo", 1e-4 if end_walls else 0.0),
                      ("y_insert_hi", p["L"] - (1e-4 if end_walls else 0.0)),
                      ("omega", omega), ("period", period), ("r_insert", r_insert),
                      ("mass", mass), ("skin", 0.5 * dmax)]:
        v.append("variable %s equal %.10g\n" % (name, val))
    for name, val in [("settle_steps", settle_steps), ("rotate_steps", rotate_steps),
                      ("dump_steps", dump_steps), ("torque_steps", torque_steps),
                      ("ntypes", n), ("tracer_stride", tracer_stride),
                      ("tracer_steps", tracer_steps)]:
        v.append("variable %s equal %d\n" % (name, val))
    with open(os.path.join(args.out, "case_vars.in"), "w") as f:
        f.write("".join(v))

    c = ["# Generated by scripts/dem/make_case.py: materials and bead classes (type k = class k).\n"]
    c.append("fix m1 all property/global youngsModulus peratomtype %s\n"
             % " ".join(["%g" % p["E"]] * n))
    c.append("fix m2 all property/global poissonsRatio peratomtype %s\n"
             % " ".join(["%g" % p["poisson"]] * n))
    c.append("fix m3 all property/global coefficientRestitution peratomtypepair %d %s\n"
             % (n, " ".join(["%g" % p["restitution"]] * (n * n))))
    c.append("fix m4 all property/global coefficientFriction peratomtypepair %d %s\n"
             % (n, " ".join(["%g" % p["friction"]] * (n * n))))
    for k in range(n):
        c.append("fix pts%d all particletemplate/sphere %d atom_type %d density constant %g "
                 "radius constant %.9g\n"
                 % (k + 1, next(seeds), k + 1, p["densities"][k], p["diameters"][k] / 2))
    c.append("fix pdd all particledistribution/discrete/massbased %d %d %s\n"
             % (next(seeds), n,
                " ".join("pts%d %.9g" % (k + 1, p["fractions"][k]) for k in range(n))))
    c.append("variable insert_seed equal %d\n" % next(seeds))
    with open(os.path.join(args.out, "case_classes.in"), "w") as f:
        f.write("".join(c))

    meta = dict(p)
    meta.update(dict(frame="axis +y through origin, periodic 0<=y<=L, gravity -z, "
                           "rotation +omega about +y, right-hand rule (shell bottom moves to -x, charge rises on -x)",
                     units="SI (m, s, kg); dump columns id type radius x y z vx vy vz",
                     omega_rad_s=omega, omega_critical_rad_s=omega_c, speed_rpm=omega * 30 / math.pi,
                     period_s=period, charge_mass_kg=mass, settle_steps=settle_steps,
                     rotate_steps=rotate_steps, rotation_start_step=settle_steps,
                     rotation_start_s=settle_steps * dt, dump_steps=dump_steps,
                     torque_steps=torque_steps, tracer_stride=tracer_stride,
                     tracer_steps=tracer_steps,
                     tracer_file="tracers.mill: beads with id % tracer_stride == 1 every "
                                 "tracer_steps (same columns as dump.mill)" if tracer_stride else "",
                     torque_file="torque.txt: step Fx Fy Fz Tx Ty Tz (N, N*m, about the origin; "
                                 "mean over the torque_steps steps ending at step; columns "
                                 "v_Fx .. v_Tz, sums over the types)",
                     torque_types_file="torque_types.txt: step, T_y of each type's shell "
                                       "mesh (f_shell<k>[5], N*m, same averaging)",
                     dump_file="dump.mill"))
    with open(os.path.join(args.out, "case.json"), "w") as f:
        json.dump(meta, f, indent=2, sort_keys=True)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
