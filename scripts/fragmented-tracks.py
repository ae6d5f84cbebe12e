#!/usr/bin/env python3
"""Per-class lever arm on a kinematic mill experiment with fragmented tracks (issue 13, item 1).

Three size classes, one tracer each, in a 300 x 280 mm mill at 55 rpm (mill frame = camera
frame: centre 0, axis +z, up +y, ccw). Each tracer loops: it rides with the shell (rigid
rotation at Omega) on a layer of random radius from the toe (-120 +- 8 deg) to the shoulder
(40 +- 8 deg), then flies back along the chord at 1.2 m/s. Sampling is non-uniform (every
2-4 ms low in the mill, Y < 0; every 6-12 ms above), locations carry 1 mm Gaussian noise, and
the tracer is lost 14 times at random times for 1.1-2.5 s (longer than the tracker's 1 s
re-link gap): the tracker cuts each tracer into about 15 fragments of unequal length. The
torque log (100 Hz) is the exact lever-arm power of the noiseless paths, P = Omega g sum M_k
<X>_k, <X>_k the time average of X over the analysed whole revolutions, plus noise.

Each CLI given runs `peptflow power` on the same files; the table gives each class's lever arm
against the truth. Standard library only.

    python3 scripts/fragmented-tracks.py --cli before=/work/main/build/apps/peptflow/peptflow \\
        --cli after=build/apps/peptflow/peptflow [--seed 7] [--seconds 60]
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile

RPM = 55.0
OMEGA = RPM * 2 * math.pi / 60  # rad/s
W = OMEGA / 1000.0  # rad/ms
G = 9.81
R = 150.0
CLASSES = [  # name, mass kg, layer radii (mm)
    ("fine", 10.0, (50.0, 140.0)),
    ("medium", 12.0, (70.0, 141.0)),
    ("coarse", 15.0, (95.0, 142.0)),
]


class Path:
    """Loops of rigid rotation toe -> shoulder and a straight flight back (mm, ms)."""

    def __init__(self, rng, radii):
        self.segments = []  # (t0, t1, kind, params)
        t = 0.0
        while t < 1e7:
            r = rng.uniform(*radii)
            a0 = math.radians(-120.0 + rng.uniform(-8, 8))
            a1 = math.radians(40.0 + rng.uniform(-8, 8))
            t1 = t + (a1 - a0) / W
            self.segments.append((t, t1, "ride", (r, a0)))
            p0 = (r * math.cos(a1), r * math.sin(a1))
            r2 = rng.uniform(*radii)
            a2 = math.radians(-120.0 + rng.uniform(-8, 8))
            p1 = (r2 * math.cos(a2), r2 * math.sin(a2))
            d = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
            t2 = t1 + d / 1.2
            self.segments.append((t1, t2, "fly", (p0, p1)))
            t = t2
            if len(self.segments) > 20000:
                break
        self.k = 0

    def at(self, t):
        while self.segments[self.k][1] < t:
            self.k += 1
        t0, t1, kind, p = self.segments[self.k]
        if kind == "ride":
            r, a0 = p
            a = a0 + W * (t - t0)
            return r * math.cos(a), r * math.sin(a)
        (x0, y0), (x1, y1) = p
        u = (t - t0) / (t1 - t0)
        return x0 + u * (x1 - x0), y0 + u * (y1 - y0)


def make(out, seed, seconds):
    rng = random.Random(seed)
    t_end = seconds * 1000.0
    revs = math.floor(t_end * RPM / 60000.0)
    span = revs * 60000.0 / RPM
    truth = {}
    for name, mass, radii in CLASSES:
        path = Path(rng, radii)
        # Exact time-average X over the span (0.1 ms trapezoid).
        n = int(round(span / 0.1))
        acc, prev = 0.0, path.at(0.0)[0]
        for i in range(1, n + 1):
            cur = path.at(i * 0.1)[0]
            acc += 0.5 * (prev + cur) * 0.1
            prev = cur
        x_cm = acc / span
        truth[name] = {"mass_kg": mass, "x_cm_mm": x_cm,
                       "lever_arm_power_W": OMEGA * G * mass * x_cm * 1e-3}
        gaps = sorted(rng.uniform(500.0, t_end - 3000.0) for _ in range(14))
        gaps = [(g, g + rng.uniform(1100.0, 1500.0)) for g in gaps]
        path.k = 0
        z0 = rng.uniform(-60.0, 60.0)
        with open(os.path.join(out, f"{name}.csv"), "w") as f:
            f.write("t,x,y,z,error,n_used\n")
            t = 0.0
            while t <= t_end:
                x, y = path.at(t)
                if not any(a <= t <= b for a, b in gaps):
                    z = z0 + 40.0 * math.sin(2 * math.pi * t / 7000.0)
                    f.write(f"{t:.3f},{x + rng.gauss(0, 1):.3f},{y + rng.gauss(0, 1):.3f},"
                            f"{z + rng.gauss(0, 1):.3f},1.0,100\n")
                t += rng.uniform(2.0, 4.0) if y < 0.0 else rng.uniform(6.0, 12.0)
    p_total = sum(c["lever_arm_power_W"] for c in truth.values())
    with open(os.path.join(out, "torque.csv"), "w") as f:
        f.write("time_s,torque_Nm\n")
        for i in range(int(round(t_end / 10.0)) + 1):
            f.write(f"{i * 0.01:.2f},{p_total / OMEGA + rng.gauss(0, 0.05):.5f}\n")
    classes = "".join(f"\n[class]\nname = {n}\ndiameter = 4\nmass = {m:g}\ndata = {n}.csv\n"
                      for n, m, _ in CLASSES)
    with open(os.path.join(out, "experiment.ini"), "w") as f:
        f.write(f"""[mill]
centre = 0,0,0
axis = 0,0,1
up = 0,1,0
diameter = 300
length = 280
speed = {RPM:g}
rotation = ccw
[charge]
bulk_density = 4650
{classes}
[measurement]
torque_log = torque.csv
empty_torque = 0
[grid]
kind = polar
nr = 15
ntheta = 36
[time]
begin = 0
end = {span / 1000.0 + 0.005:.4f}
""")
    return truth, span


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", action="append", required=True, help="LABEL=PATH of a peptflow CLI")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--seconds", type=float, default=120.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        truth, span = make(tmp, args.seed, args.seconds)
        results = {}
        for spec in args.cli:
            label, cli = spec.split("=", 1)
            out = os.path.join(tmp, "out_" + label)
            subprocess.run([cli, "power", os.path.join(tmp, "experiment.ini"), "-o", out,
                            "--no-bench"], check=True, capture_output=True, text=True)
            with open(os.path.join(out, "summary.json")) as f:
                s = json.load(f)
            results[label] = s
    labels = [spec.split("=", 1)[0] for spec in args.cli]
    print(f"seed {args.seed}, {args.seconds:g} s recorded, {span / 1000.0:.3f} s analysed "
          f"(whole revolutions at {RPM:g} rpm)")
    head = "| class | truth (W) | " + " | ".join(f"{l}: lever arm (W) | {l}: error | {l}: fragments / physical"
                                                for l in labels) + " |"
    print(head)
    print("|---|---:|" + "---:|---:|---:|" * len(labels))
    for name, _, _ in CLASSES + [("total", 0, 0)]:
        t = (sum(c["lever_arm_power_W"] for c in truth.values()) if name == "total"
             else truth[name]["lever_arm_power_W"])
        row = f"| {name} | {t:.3f} |"
        for l in labels:
            s = results[l]
            est = s["estimators"]["lever_arm"]
            p = est["power_W"] if name == "total" else est["per_class"][name]["power_W"]
            if name == "total":
                frag = ""
            else:
                c = next(c for c in s["classes"] if c["name"] == name)
                frag = f"{c['tracers']} / {c.get('physical_tracers', '-')}"
            row += f" {p:.3f} | {100.0 * (p / t - 1.0):+.2f} % | {frag} |"
        print(row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
