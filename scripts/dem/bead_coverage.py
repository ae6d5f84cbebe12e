#!/usr/bin/env python3
"""Coverage of the lever arm's tracer-jackknife interval on a DEM case, with every bead a tracer.

    bead_coverage.py CASE_DIR [--discard 1.0] [--revs 1,2,4,8,16] [--tracers 3,5,10] [--repeats 3]

The lever arm of a class from n tracers (equal weighting) is Omega g M times the mean over the
tracers of each one's time-mean X (the mill-frame horizontal, X > 0 where the charge rises), and
the jackknife over the tracers gives se = sd / sqrt(n) with n - 1 degrees of freedom
(docs/power.md). So the coverage of the interval can be measured on every bead of CASE_DIR/dump.mill
(scripts/dem/run_case.sh), not only the few virtual-PEPT candidates: the record after --discard s
is cut into disjoint windows of T revolutions; in each window the beads of a class are shuffled into
disjoint groups of n (--repeats shuffles). Printed per class and T:

  - sd of the window's all-bead value about the whole-run value (the class's own fluctuation,
    which all tracers share), and sd of one bead's and of an n-bead mean, relative to it;
  - skewness and excess kurtosis of the beads' window means;
  - the share of groups whose t_{0.975,n-1} se interval (what the report prints) and whose +-2 se
    interval covers the whole-run all-bead value, and the t interval's coverage of the window's
    own all-bead value;
  - the layer memory: the integrated autocorrelation time (Geyer) of a bead's 2-revolution window
    means, pooled over the class.

Only the Python standard library is used; reading a 0.5 GB dump takes a few minutes.
"""

import argparse
import json
import math
import os
import random
import statistics as st
import sys

T975 = {1: 12.7062, 2: 4.302653, 3: 3.182446, 4: 2.776445, 5: 2.570582, 6: 2.446912,
        7: 2.364624, 8: 2.306004, 9: 2.262157}


def read_x(case, meta):
    """Mill-frame X (m) of every bead per frame, and the frame times (s after rotation start).
    DEM frame (scripts/dem/make_case.py): axis +y, gravity -z, the charge rises on -x."""
    steps, xs, types = [], {}, {}
    with open(os.path.join(case, meta.get("dump_file", "dump.mill"))) as f:
        while True:
            if not f.readline():
                break
            steps.append(int(f.readline()))
            f.readline()
            n = int(f.readline())
            for _ in range(5):
                f.readline()
            for _ in range(n):
                p = f.readline().split()
                i = int(p[0])
                xs.setdefault(i, []).append(-float(p[3]))
                types[i] = int(p[1])
    t = [(s - meta["rotation_start_step"]) * meta["dt"] for s in steps]
    return t, xs, types


def wmean(a, lo, hi):
    """Time mean over frames lo..hi with trapezoid weights (half weights at the ends)."""
    return (sum(a[lo + 1:hi]) + 0.5 * (a[lo] + a[hi])) / (hi - lo)


def memory_revs(series):
    """Integrated autocorrelation time (in windows) of per-bead series, each centred on its own
    mean, pooled; Geyer's initial positive monotone sequence."""
    d = [[v - st.fmean(s) for v in s] for s in series]
    n = len(d[0])
    c0 = st.fmean(v * v for s in d for v in s)
    rho = [1.0] + [st.fmean(s[i] * s[i + k] for s in d for i in range(n - k)) / c0
                   for k in range(1, n // 2)]
    tau, prev = -1.0, float("inf")
    for m in range((len(rho) - 1) // 2 + 1):
        if 2 * m + 1 >= len(rho):
            break
        g = min(prev, rho[2 * m] + rho[2 * m + 1])
        if g <= 0:
            break
        tau, prev = tau + 2 * g, g
    return max(1.0, tau)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("case")
    ap.add_argument("--discard", type=float, default=1.0)
    ap.add_argument("--revs", default="1,2,4,8,16")
    ap.add_argument("--tracers", default="3,5,10")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args(argv)
    with open(os.path.join(a.case, "case.json")) as f:
        meta = json.load(f)
    t, xs, types = read_x(a.case, meta)
    period = meta["period_s"]
    fps = 1.0 / (t[1] - t[0])
    i0 = next(k for k, v in enumerate(t) if v >= a.discard - 1e-9)
    i1 = max(k for k, v in enumerate(t) if v <= meta["rotate"] + 1e-9)
    classes = sorted(set(types.values()))
    beads = {c: [xs[i] for i in sorted(xs) if types[i] == c] for c in classes}
    names = {c: "%gmm" % (1e3 * meta["diameters"][c - 1]) for c in classes}
    run = {c: st.fmean(wmean(x, i0, i1) for x in beads[c]) for c in classes}
    rng = random.Random(a.seed)
    ns = [int(v) for v in a.tracers.split(",")]
    print("%s: %d frames, %.1f revolutions after %g s; whole-run X_cm %s" % (
        a.case, i1 - i0 + 1, (t[i1] - t[i0]) / period, a.discard,
        ", ".join("%s %.2f mm" % (names[c], 1e3 * run[c]) for c in classes)))
    for c in classes:
        w2 = 2 * period * fps
        nw = int((i1 - i0) / w2)
        ser = [[wmean(x, i0 + int(round(w * w2)), i0 + int(round((w + 1) * w2)))
                for w in range(nw)] for x in beads[c]]
        print("%s: %d beads, layer memory %.1f revolutions" % (names[c], len(beads[c]),
                                                               2 * memory_revs(ser)))
    print("| class | T (rev) | windows | window all-bead sd | one bead sd | skew | ex. kurt | " +
          " | ".join("n=%d: mean sd, t95 covers, t95 (window), 2se" % n for n in ns) + " |")
    total = {n: [0, 0, 0] for n in ns}
    for T in [int(v) for v in a.revs.split(",")]:
        wlen = T * period * fps
        nw = int((i1 - i0) / wlen + 1e-9)
        for c in classes:
            A, sd1, sk, ku = [], [], [], []
            cov = {n: [0, 0, 0, 0] for n in ns}
            for w in range(nw):
                lo, hi = i0 + int(round(w * wlen)), i0 + int(round((w + 1) * wlen))
                v = [wmean(x, lo, hi) for x in beads[c]]
                m, s = st.fmean(v), st.pstdev(v)
                A.append(m)
                sd1.append(s)
                sk.append(st.fmean(((x - m) / s) ** 3 for x in v))
                ku.append(st.fmean(((x - m) / s) ** 4 for x in v) - 3)
                for n in ns:
                    for _ in range(a.repeats):
                        idx = list(range(len(v)))
                        rng.shuffle(idx)
                        for g in range(len(idx) // n):
                            grp = [v[idx[n * g + j]] for j in range(n)]
                            gm, se = st.fmean(grp), st.stdev(grp) / math.sqrt(n)
                            cov[n][0] += 1
                            cov[n][1] += abs(gm - run[c]) <= T975[n - 1] * se
                            cov[n][2] += abs(gm - m) <= T975[n - 1] * se
                            cov[n][3] += abs(gm - run[c]) <= 2 * se
            for n in ns:
                for k in range(3):
                    total[n][k] += cov[n][k]
            sda = st.stdev(A) / run[c] if len(A) > 1 else float("nan")
            print("| %s | %d | %d | %.4f | %.3f | %+.2f | %+.2f | %s |" % (
                names[c], T, nw, sda, st.fmean(sd1) / run[c], st.fmean(sk), st.fmean(ku),
                " | ".join("%.3f, %.1f %%, %.1f %%, %.1f %%" % (
                    st.fmean(sd1) / run[c] / math.sqrt(n), 100 * cov[n][1] / cov[n][0],
                    100 * cov[n][2] / cov[n][0], 100 * cov[n][3] / cov[n][0]) for n in ns)))
    for n in ns:
        print("n = %d: the t95 interval covers the whole-run value in %.1f %% of %d groups, the "
              "window's own all-bead value in %.1f %%" % (
                  n, 100 * total[n][1] / total[n][0], total[n][0], 100 * total[n][2] / total[n][0]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
