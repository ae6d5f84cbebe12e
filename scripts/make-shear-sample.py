#!/usr/bin/env python3
"""Generates data-samples/mill-shear/: a synthetic mill experiment that favours no estimator.

The bundled data-samples/mill/ scene turns its rising charge rigidly at Omega and slows its
cascade into the toe so that the cascade carries no net gravity torque: by construction the
seed paper's rising-cell sum then equals the lever arm. This scene does neither:
  - shear across the rising layer: a tracer on a layer of radius r rides from the toe
    (about -120 deg) to the shoulder (about 40 deg) at omega(r) = Omega (0.3 + 0.6 (r - 50)/90)
    (0.3 Omega at r = 50 mm, 0.9 Omega at the shell, as in the DEM charge of docs/dem.md);
  - a cascade that carries torque: back along the chord at a uniform 1.2 m/s, so the
    cascade's time-average X is (X_shoulder + X_toe)/2 > 0.
Everything else (mill, camera transformation, classes, sampling, noise, torque-log form) is
as in scripts/make-mill-sample.py. The torque log is made from the angular-momentum balance of
the noiseless paths: in steady state the shell supplies the charge's mean gravity torque,
P = Omega g sum_k M_k <X>_k, whatever the velocities. truth.json records that power and, for
the estimators that measure something else, the rate at which the rising charge gains
potential energy, g sum_k M_k <max(Vy, 0)>_k (what cellwise_rising and the potential part of
the energy route measure), per class and in total.
Run: python3 scripts/make-shear-sample.py data-samples/mill-shear
"""
import argparse
import json
import math
import os
import random

_ARGS = argparse.ArgumentParser(description="synthetic mill experiment that favours no estimator (shear, a cascade with torque)")
_ARGS.add_argument("out", nargs="?", default="data-samples/mill-shear")
_ARGS.add_argument("--rpm", type=float, default=55.0, help="mill speed (rpm)")
_ARGS.add_argument("--seconds", type=float, default=30.0, help="duration of the recording (s)")
_ARGS.add_argument("--shoulder-deg", type=float, default=40.0, help="mean shoulder angle (deg)")
_ARGS.add_argument("--seed", type=int, default=20261222)
_ARGS.add_argument("--experiment", action="store_true", help="also write experiment.ini")
OPTS = _ARGS.parse_args()

OUT = OPTS.out
SEED = OPTS.seed
R = 150.0
L = 280.0
RPM = OPTS.rpm
OMEGA = RPM * 2 * math.pi / 60  # rad/s
G = 9.81
T_END_MS = OPTS.seconds * 1000.0
# The analysed span: the recording's whole revolutions from t = 0 (peptflow power analyses the
# PEPT data and the torque log over the same whole revolutions).
REVOLUTIONS = math.floor(T_END_MS * RPM / 60000.0 + 1e-9)
T_SPAN_MS = REVOLUTIONS * 60000.0 / RPM
SHOULDER_DEG = OPTS.shoulder_deg
T_EMPTY = 0.35
CENTRE = (300.0, 250.0, 356.0)
AXIS = (0.2, 0.0, 1.0)
UP = (0.0, 1.0, 0.0)
ROTATION = "cw"
CLASSES = [
    # name, bead mm, mass kg, layer radii (mm), tracers
    ("3mm", 3.0, 12.0, (50.0, 140.0), 3),
    ("6mm", 6.0, 15.0, (70.0, 140.0), 3),
]
V_CASCADE = 1.2  # m/s = mm/ms


def norm(v):
    n = math.sqrt(sum(c * c for c in v))
    return tuple(c / n for c in v)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


# Mill axes in camera coordinates (mill_frame.hpp): Y = up orthogonalised; X = s (Y x a);
# Z = s a with s = +1 for ccw, -1 for cw.
A = norm(AXIS)
s = 1.0 if ROTATION == "ccw" else -1.0
Y = norm(tuple(u - dot(UP, A) * a for u, a in zip(UP, A)))
X = tuple(s * c for c in cross(Y, A))
Z = tuple(s * c for c in A)


def to_camera(p):
    return tuple(CENTRE[i] + p[0] * X[i] + p[1] * Y[i] + p[2] * Z[i] for i in range(3))


def vel_to_camera(v):
    return tuple(v[0] * X[i] + v[1] * Y[i] + v[2] * Z[i] for i in range(3))


def shear(r):
    """omega / Omega of the rising layer at radius r (mm): 0.3 at 50 mm, 0.9 at 140 mm."""
    return 0.3 + 0.6 * (r - 50.0) / 90.0


class Path:
    """Piecewise path of one tracer in the transverse plane (mm, ms)."""

    def __init__(self, rng, radii):
        self.segments = []  # (t0, t1, kind, params)
        t = rng.uniform(-800.0, 0.0)  # random phase
        w = OMEGA / 1000.0  # rad/ms
        while t < T_END_MS:
            r = rng.uniform(*radii)
            th_t = math.radians(-120.0 + rng.gauss(0.0, 4.0))
            th_s = math.radians(SHOULDER_DEG + rng.gauss(0.0, 4.0))
            wr = w * shear(r)
            dt_arc = (th_s - th_t) / wr
            self.segments.append((t, t + dt_arc, "arc", (r, th_t, wr)))
            t += dt_arc
            p0 = (r * math.cos(th_s), r * math.sin(th_s))
            p1 = (r * math.cos(th_t), r * math.sin(th_t))
            d = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
            dt_ch = d / V_CASCADE
            # Uniform speed along the chord (c = 0): the cascade's time-average X is the
            # chord's midpoint X, > 0, so the cascade carries gravity torque.
            self.segments.append((t, t + dt_ch, "chord", (p0, p1, 0.0)))
            t += dt_ch
        self.k = 0

    def at(self, t):
        """Position (mm) and velocity (mm/ms) at time t (ms), t non-decreasing."""
        while self.segments[self.k][1] < t:
            self.k += 1
        t0, t1, kind, par = self.segments[self.k]
        if kind == "arc":
            r, th0, w = par
            th = th0 + w * (t - t0)
            return (r * math.cos(th), r * math.sin(th)), (-r * w * math.sin(th), r * w * math.cos(th))
        p0, p1, c = par
        tau = (t - t0) / (t1 - t0)
        u = tau + c * tau * (1.0 - tau)
        du = (1.0 + c * (1.0 - 2.0 * tau)) / (t1 - t0)
        v = ((p1[0] - p0[0]) * du, (p1[1] - p0[1]) * du)
        return (p0[0] + u * (p1[0] - p0[0]), p0[1] + u * (p1[1] - p0[1])), v


def main():
    rng = random.Random(SEED)
    os.makedirs(OUT, exist_ok=True)
    truth = {"seed": SEED, "omega_rad_s": OMEGA, "g": G, "classes": {}}
    p_total = 0.0
    pe_total = p_span_total = 0.0
    for name, bead, mass, radii, ntracers in CLASSES:
        rows = []
        x_means, x_span = [], []
        vy_means, vy_span = [], []
        for tracer in range(ntracers):
            path = Path(rng, radii)
            z0 = rng.uniform(-40.0, 40.0)
            tz = rng.uniform(6000.0, 9000.0)
            phz = rng.uniform(0.0, 2 * math.pi)
            # Exact time-average X on a fine grid (trapezoid, 0.1 ms).
            fine = Path.__new__(Path)
            fine.segments, fine.k = path.segments, 0
            n = int(T_END_MS / 0.1)
            n_span = min(n, int(round(T_SPAN_MS / 0.1)))
            acc = 0.0
            acc_vy = 0.0
            span_x = span_vy = 0.0
            p_prev, v_prev = fine.at(0.0)
            for i in range(1, n + 1):
                p_cur, v_cur = fine.at(i * 0.1)
                acc += 0.5 * (p_prev[0] + p_cur[0]) * 0.1
                acc_vy += 0.5 * (max(v_prev[1], 0.0) + max(v_cur[1], 0.0)) * 0.1
                p_prev, v_prev = p_cur, v_cur
                if i == n_span:
                    span_x, span_vy = acc, acc_vy
            x_means.append(acc / T_END_MS)
            vy_means.append(acc_vy / T_END_MS)  # mm/ms = m/s
            x_span.append(span_x / (n_span * 0.1))
            vy_span.append(span_vy / (n_span * 0.1))
            path.k = 0
            t = 0.0
            while t <= T_END_MS:
                (px, py), (vx, vy) = path.at(t)
                pz = z0 + 60.0 * math.sin(2 * math.pi * t / tz + phz)
                vz = 60.0 * 2 * math.pi / tz * math.cos(2 * math.pi * t / tz + phz)
                pc = to_camera((px + rng.gauss(0, 0.5), py + rng.gauss(0, 0.5), pz + rng.gauss(0, 0.5)))
                vc = vel_to_camera((vx + rng.gauss(0, 0.02), vy + rng.gauss(0, 0.02), vz + rng.gauss(0, 0.02)))
                err = 1.0 + 0.5 * rng.random()
                rows.append((t, pc, err, tracer, vc))
                t += rng.uniform(4.0, 6.0)
        rows.sort(key=lambda r: (r[0], r[3]))
        with open(os.path.join(OUT, f"class_{name}.csv"), "w") as f:
            f.write("t,x,y,z,error,n_used,tracer,vx,vy,vz\n")
            for t, pc, err, tracer, vc in rows:
                f.write(f"{t:.3f},{pc[0]:.2f},{pc[1]:.2f},{pc[2]:.2f},{err:.2f},100,{tracer},"
                        f"{vc[0]:.4f},{vc[1]:.4f},{vc[2]:.4f}\n")
        x_rec = sum(x_means) / len(x_means)  # mm, the whole recording's (the torque log's)
        p_total += OMEGA * G * mass * x_rec * 1e-3
        # The truth over the analysed whole revolutions (the whole recording when it is such).
        xs, vys = (x_span, vy_span) if T_SPAN_MS < T_END_MS - 1e-6 else (x_means, vy_means)
        x_cm = sum(xs) / len(xs)  # mm
        p = OMEGA * G * mass * x_cm * 1e-3
        pe = G * mass * sum(vys) / len(vys)
        truth["classes"][name] = {"mass_kg": mass, "x_cm_mm": x_cm, "lever_arm_power_W": p,
                                  "rising_potential_energy_rate_W": pe}
        p_span_total += p
        pe_total += pe
    if T_SPAN_MS < T_END_MS - 1e-6:
        truth["span_s"] = [0.0, T_SPAN_MS / 1000.0]
        truth["revolutions"] = REVOLUTIONS
        truth["torque_log_power_W"] = p_total  # the whole recording's, which the log encodes
    truth["lever_arm_power_W"] = p_span_total
    truth["shell_power_W"] = p_span_total  # the angular-momentum balance of the noiseless paths
    truth["rising_potential_energy_rate_W"] = pe_total
    truth["empty_torque_Nm"] = T_EMPTY
    # Torque log: 100 Hz over the same span.
    with open(os.path.join(OUT, "torque.csv"), "w") as f:
        f.write("time_s,torque_Nm\n")
        for i in range(0, int(round(T_END_MS / 10.0)) + 1):
            t = i * 0.01
            T = p_total / OMEGA + T_EMPTY + 0.15 * math.sin(8 * OMEGA * t) + rng.gauss(0, 0.3)
            f.write(f"{t:.2f},{T:.4f}\n")
    with open(os.path.join(OUT, "truth.json"), "w") as f:
        json.dump(truth, f, indent=2)
        f.write("\n")
    if OPTS.experiment:
        write_experiment()
    print(f"lever-arm power {p_total:.3f} W; torque {p_total / OMEGA + T_EMPTY:.4f} N m")


EXPERIMENT = """# Synthetic mill experiment made by scripts/make-mill-sample.py {args}
# (the scene of data-samples/mill at another speed; relative paths are relative to this file).

[mill]
centre = 300,250,356
axis = 0.2,0,1
up = 0,1,0
diameter = 300
length = 280
speed = {rpm:g}
rotation = cw

[charge]
bulk_density = 4650
{classes}
[measurement]
torque_log = torque.csv
empty_torque = {empty:g}
revolutions_per_block = 2

[grid]
kind = polar
nr = 15
ntheta = 36

[blocks]
count = 10

[time]
begin = 0
end = {end:.9g}
"""


def write_experiment():
    classes = "".join(f"\n[class]\nname = {n}\ndiameter = {b:g}\nmass = {m:g}\ndata = class_{n}.csv\n"
                      for n, b, m, _, _ in CLASSES)
    args = f"--rpm {RPM:g} --seconds {T_END_MS / 1000.0:.9g} --shoulder-deg {SHOULDER_DEG:g} --seed {SEED}"
    with open(os.path.join(OUT, "experiment.ini"), "w") as f:
        f.write(EXPERIMENT.format(args=args, rpm=RPM, classes=classes, empty=T_EMPTY,
                                  end=T_END_MS / 1000.0))


main()
