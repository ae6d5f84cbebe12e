"""The synthetic mill scenes of scripts/make-mill-sample.py (data-samples/mill/) and
scripts/make-shear-sample.py (data-samples/mill-shear/): one mill, camera transformation,
sampling, noise and torque-log form; the scripts choose the classes, the seed, and how the
rising layer turns (rigidly or with shear) and how the cascade falls (torque-free or not).
Standard library only. The random draws come in the same order for every scene, so each
script's defaults reproduce its sample byte for byte.
"""
import argparse
import json
import math
import os
import random

R = 150.0
L = 280.0
G = 9.81
T_EMPTY = 0.35
CENTRE = (300.0, 250.0, 356.0)
AXIS = (0.2, 0.0, 1.0)
UP = (0.0, 1.0, 0.0)
ROTATION = "cw"
V_CASCADE = 1.2  # m/s = mm/ms


class Scene:
    """What a script chooses: its parsed options (out, rpm, seconds, shoulder_deg, seed,
    experiment), its classes [(name, bead mm, mass kg, layer radii mm, tracers)], shear(r)
    (omega / Omega of the rising layer at radius r; None: rigid rotation), whether the
    cascade is torque-free, and whether truth.json records the rising charge's potential-
    energy gain rate (and the shell power) beside the lever-arm power."""

    def __init__(self, opts, classes, script, sample, shear=None, torque_free_cascade=True,
                 energy_truth=False):
        self.out, self.seed, self.rpm = opts.out, opts.seed, opts.rpm
        self.omega = opts.rpm * 2 * math.pi / 60  # rad/s
        self.t_end_ms = opts.seconds * 1000.0
        self.shoulder_deg = opts.shoulder_deg
        self.experiment = opts.experiment
        self.classes, self.script, self.sample = classes, script, sample
        self.shear, self.torque_free_cascade = shear, torque_free_cascade
        self.energy_truth = energy_truth


def arguments(description, out, seed):
    """The options every scene takes (the defaults make the bundled sample)."""
    args = argparse.ArgumentParser(description=description)
    args.add_argument("out", nargs="?", default=out)
    args.add_argument("--rpm", type=float, default=55.0, help="mill speed (rpm)")
    args.add_argument("--seconds", type=float, default=30.0, help="duration of the recording (s)")
    args.add_argument("--shoulder-deg", type=float, default=40.0, help="mean shoulder angle (deg)")
    args.add_argument("--seed", type=int, default=seed)
    args.add_argument("--experiment", action="store_true", help="also write experiment.ini")
    return args.parse_args()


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


class Path:
    """Piecewise path of one tracer in the transverse plane (mm, ms)."""

    def __init__(self, rng, radii, scene):
        self.segments = []  # (t0, t1, kind, params)
        t = rng.uniform(-800.0, 0.0)  # random phase
        w = scene.omega / 1000.0  # rad/ms
        while t < scene.t_end_ms:
            r = rng.uniform(*radii)
            th_t = math.radians(-120.0 + rng.gauss(0.0, 4.0))
            th_s = math.radians(scene.shoulder_deg + rng.gauss(0.0, 4.0))
            wr = w if scene.shear is None else w * scene.shear(r)
            dt_arc = (th_s - th_t) / wr
            self.segments.append((t, t + dt_arc, "arc", (r, th_t, wr)))
            t += dt_arc
            p0 = (r * math.cos(th_s), r * math.sin(th_s))
            p1 = (r * math.cos(th_t), r * math.sin(th_t))
            d = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
            dt_ch = d / V_CASCADE
            c = 0.0
            if scene.torque_free_cascade:
                # Progress along the chord u(tau) = tau + c tau (1 - tau) (tau: time fraction):
                # decelerating into the toe, with c chosen so that the chord's time-average X
                # is zero (mean u = 1/2 + c/6 = X_s / (X_s - X_t)): the cascade then exerts no
                # net gravity torque and the charge's torque is that of the en-masse region.
                # Otherwise uniform speed (c = 0): the cascade's time-average X is the chord's
                # midpoint X, > 0, so the cascade carries gravity torque.
                u_mean = p0[0] / (p0[0] - p1[0])
                c = min(1.0, max(0.0, 6.0 * (u_mean - 0.5)))
            self.segments.append((t, t + dt_ch, "chord", (p0, p1, c)))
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


def whole_revolutions(scene):
    """The recording's whole revolutions from t = 0 and the time they end (ms): the span
    peptflow power analyses (PEPT data and torque log alike)."""
    revolutions = math.floor(scene.t_end_ms * scene.rpm / 60000.0 + 1e-9)
    return revolutions, revolutions * 60000.0 / scene.rpm


def _time_averages(path, scene):
    """Exact time-averages of X (mm) and of max(Vy, 0) (mm/ms = m/s) of the noiseless path
    on a fine grid (trapezoid, 0.1 ms): over the whole recording (what the torque log is made
    from) and over its whole revolutions (the analysed span)."""
    fine = Path.__new__(Path)
    fine.segments, fine.k = path.segments, 0
    n = int(scene.t_end_ms / 0.1)
    n_span = min(n, int(round(whole_revolutions(scene)[1] / 0.1)))
    acc = 0.0
    acc_vy = 0.0
    span = (0.0, 0.0)
    p_prev, v_prev = fine.at(0.0)
    for i in range(1, n + 1):
        p_cur, v_cur = fine.at(i * 0.1)
        acc += 0.5 * (p_prev[0] + p_cur[0]) * 0.1
        acc_vy += 0.5 * (max(v_prev[1], 0.0) + max(v_cur[1], 0.0)) * 0.1
        p_prev, v_prev = p_cur, v_cur
        if i == n_span:
            span = (acc, acc_vy)
    span_ms = n_span * 0.1
    return (acc / scene.t_end_ms, acc_vy / scene.t_end_ms, span[0] / span_ms,
            span[1] / span_ms)


def _write_class(scene, rng, name, radii, ntracers):
    """class_NAME.csv of one size class; returns the tracers' time-averages of X and of
    the rising speed (_time_averages)."""
    rows = []
    means = []  # per tracer: X and rising speed over the recording, then over the span
    for tracer in range(ntracers):
        path = Path(rng, radii, scene)
        z0 = rng.uniform(-40.0, 40.0)
        tz = rng.uniform(6000.0, 9000.0)
        phz = rng.uniform(0.0, 2 * math.pi)
        means.append(_time_averages(path, scene))
        path.k = 0
        t = 0.0
        while t <= scene.t_end_ms:
            (px, py), (vx, vy) = path.at(t)
            pz = z0 + 60.0 * math.sin(2 * math.pi * t / tz + phz)
            vz = 60.0 * 2 * math.pi / tz * math.cos(2 * math.pi * t / tz + phz)
            pc = to_camera((px + rng.gauss(0, 0.5), py + rng.gauss(0, 0.5), pz + rng.gauss(0, 0.5)))
            vc = vel_to_camera((vx + rng.gauss(0, 0.02), vy + rng.gauss(0, 0.02), vz + rng.gauss(0, 0.02)))
            err = 1.0 + 0.5 * rng.random()
            rows.append((t, pc, err, tracer, vc))
            t += rng.uniform(4.0, 6.0)
    rows.sort(key=lambda r: (r[0], r[3]))
    with open(os.path.join(scene.out, f"class_{name}.csv"), "w") as f:
        f.write("t,x,y,z,error,n_used,tracer,vx,vy,vz\n")
        for t, pc, err, tracer, vc in rows:
            f.write(f"{t:.3f},{pc[0]:.2f},{pc[1]:.2f},{pc[2]:.2f},{err:.2f},100,{tracer},"
                    f"{vc[0]:.4f},{vc[1]:.4f},{vc[2]:.4f}\n")
    return means


def generate(scene):
    """Writes the class files, torque.csv, truth.json (and experiment.ini when asked)."""
    rng = random.Random(scene.seed)
    os.makedirs(scene.out, exist_ok=True)
    omega = scene.omega
    truth = {"seed": scene.seed, "omega_rad_s": omega, "g": G, "classes": {}}
    p_total = 0.0  # the whole recording's: the torque log is made from it
    p_span_total = 0.0
    pe_total = 0.0
    revolutions, span_ms = whole_revolutions(scene)
    partial = span_ms < scene.t_end_ms - 1e-6  # the recording is not whole revolutions
    for name, bead, mass, radii, ntracers in scene.classes:
        means = _write_class(scene, rng, name, radii, ntracers)
        x_rec = sum(m[0] for m in means) / len(means)  # mm
        p_rec = omega * G * mass * x_rec * 1e-3
        p_total += p_rec
        # The truth is that of the analysed whole revolutions.
        k = 2 if partial else 0
        x_cm = sum(m[k] for m in means) / len(means)
        p = omega * G * mass * x_cm * 1e-3
        truth["classes"][name] = {"mass_kg": mass, "x_cm_mm": x_cm, "lever_arm_power_W": p}
        if scene.energy_truth:
            pe = G * mass * sum(m[k + 1] for m in means) / len(means)
            truth["classes"][name]["rising_potential_energy_rate_W"] = pe
            pe_total += pe
        if partial:
            truth["classes"][name]["recording_lever_arm_power_W"] = p_rec
        p_span_total += p
    if partial:
        truth["span_s"] = [0.0, span_ms / 1000.0]
        truth["revolutions"] = revolutions
        truth["torque_log_power_W"] = p_total
    truth["lever_arm_power_W"] = p_span_total
    if scene.energy_truth:
        # The angular-momentum balance of the noiseless paths.
        truth["shell_power_W"] = p_span_total
        truth["rising_potential_energy_rate_W"] = pe_total
    truth["empty_torque_Nm"] = T_EMPTY
    # Torque log: 100 Hz over the same span.
    with open(os.path.join(scene.out, "torque.csv"), "w") as f:
        f.write("time_s,torque_Nm\n")
        for i in range(0, int(round(scene.t_end_ms / 10.0)) + 1):
            t = i * 0.01
            T = p_total / omega + T_EMPTY + 0.15 * math.sin(8 * omega * t) + rng.gauss(0, 0.3)
            f.write(f"{t:.2f},{T:.4f}\n")
    with open(os.path.join(scene.out, "truth.json"), "w") as f:
        json.dump(truth, f, indent=2)
        f.write("\n")
    if scene.experiment:
        write_experiment(scene)
    print(f"lever-arm power {p_total:.3f} W; torque {p_total / omega + T_EMPTY:.4f} N m")


EXPERIMENT = """# Synthetic mill experiment made by scripts/{script} {args}
# (the scene of data-samples/{sample} at another speed; relative paths are relative to this file).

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


def write_experiment(scene):
    classes = "".join(f"\n[class]\nname = {n}\ndiameter = {b:g}\nmass = {m:g}\ndata = class_{n}.csv\n"
                      for n, b, m, _, _ in scene.classes)
    end_s = scene.t_end_ms / 1000.0
    args = f"--rpm {scene.rpm:g} --seconds {end_s:.9g} --shoulder-deg {scene.shoulder_deg:g} --seed {scene.seed}"
    with open(os.path.join(scene.out, "experiment.ini"), "w") as f:
        f.write(EXPERIMENT.format(script=scene.script, sample=scene.sample, args=args,
                                  rpm=scene.rpm, classes=classes, empty=T_EMPTY, end=end_s))
