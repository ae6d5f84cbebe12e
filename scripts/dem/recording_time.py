#!/usr/bin/env python3
"""How long to record: each estimator's error per class against observation time, and the
coverage of the reported intervals, from one long LIGGGHTS case.

    recording_time.py CASE_DIR --peptflow build/apps/peptflow/peptflow --out docs/dem-recording
        [--revs 1,2,4,8,16] [--tracers-per-class 12] [--discard 1.0] [--no-vpept]

CASE_DIR is a case of scripts/dem/run_case.sh with per-type shell meshes (torque_types.txt)
and virtual-PEPT candidates (tracers.mill), on which scripts/dem/validate.py has run (its
out_all/summary.json holds each estimator's per-class value from every bead of the whole run).

The record after --discard seconds is cut into disjoint windows of T mill revolutions
(T in --revs). For every window and every candidate tracer j (the j-th candidate of each
class, up to --tracers-per-class), `peptflow power` runs on one tracer per class: its exact
DEM path (tracers.mill, 1 ms, with the dumped velocities: ideal PEPT) and, unless
--no-vpept, the same path through the simulated camera, reconstruction and tracking
(virtual PEPT). Per estimator, class and T it reports, over all windows and tracers:

  - the mean and the scatter (sd) of the ratio to the class's DEM shell power (the class's
    share of the shell torque over the whole run), and the RMS relative error;
  - the coverage of the reported ±2σ and of the 95 % interval (t quantile of the reported
    degrees of freedom) around the estimator's own all-bead value of the whole run (what an
    unbiased interval must cover), over the windows whose error is determined;
  - for the lever arm, the recording time at which the scatter reaches ±5 %.

Writes OUT.md, OUT.csv, OUT.svg (error against T, standard-library SVG) and keeps the raw
per-window results in CASE_DIR/recording/results.json (reused unless --rerun).
Only the Python standard library is used.
"""

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import validate  # noqa: E402

ESTIMATORS = validate.ESTIMATORS


def load_frames(path):
    """tracers.mill as a list of (timestep, bounds lines, columns line, {id: row line})."""
    frames = []
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                return frames
            step = int(f.readline())
            f.readline()
            n = int(f.readline())
            bounds = [f.readline() for _ in range(4)]
            cols = f.readline()
            rows = {}
            for _ in range(n):
                r = f.readline()
                rows[int(r.split(None, 1)[0])] = r
            frames.append((step, bounds, cols, rows))


def write_window_dump(frames, path, ids, step0, step1):
    """The frames with step0 <= step <= step1, only the beads `ids`: one small dump per run,
    so that each `peptflow power` reads kilobytes, not the whole tracers.mill."""
    out = []
    for step, bounds, cols, rows in frames:
        if step0 <= step <= step1:
            sel = [rows[i] for i in ids if i in rows]
            out.append("ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\n" % (step, len(sel)))
            out += bounds
            out.append(cols)
            out += sel
    with open(path, "w") as f:
        f.write("".join(out))


def window_ini(case_dir, meta, mass, diam, classes, t0, t1, vpept, title):
    text = validate.experiment_ini(meta, mass, diam, classes, t0, title)
    # The windows' files live in CASE_DIR/recording: name the case's files absolutely.
    for name in ("torque.csv",):
        text = re.sub(r"(?m)^(data|torque_log) = %s" % re.escape(name),
                      lambda m: "%s = %s" % (m.group(1), os.path.join(case_dir, name)), text)
    text = re.sub(r"(?m)^end = .*$", "end = %.6f" % t1, text)
    if not vpept:
        text = text.replace("virtual_pept = true\n", "")
    return text


def read_estimators_csv(path):
    """{(estimator, class): (power, stderr or None, interval95 or None)}"""
    out = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["estimator"] not in ESTIMATORS:
                continue
            det = r["interval95_W"] not in ("", None)
            out[(r["estimator"], r["class"])] = (
                float(r["power_W"]), float(r["stderr_W"]) if det else None,
                float(r["interval95_W"]) if det else None)
    return out


def run_windows(args, case_dir, meta, mass, diam, tracers, names):
    period = meta["period_s"]
    end = meta["rotate"]
    work = os.path.abspath(args.work) if args.work else os.path.join(case_dir, "recording")
    os.makedirs(work, exist_ok=True)
    cache = os.path.join(work, "results.json")
    if os.path.exists(cache) and os.path.getsize(cache) > 2 and not args.rerun:
        with open(cache) as f:
            return json.load(f)
    results = []
    modes = [False] if args.no_vpept else [False, True]
    ntr = max(min(args.tracers_per_class, len(v)) for v in tracers.values())
    frames = load_frames(os.path.join(case_dir, "tracers.mill"))
    origin, dt = meta["rotation_start_step"], meta["dt"]
    for g, T in [(g, T) for g in args.groups for T in args.revs]:
        # A window ends a few torque blocks after T revolutions so that its torque log holds T
        # whole revolutions (the log's samples sit at the centres of 1 ms blocks).
        pad = 3 * meta["torque_steps"] * meta["dt"]
        nwin = int((end - pad - args.discard) / (T * period) + 1e-9)
        for w in range(nwin):
            t0 = args.discard + w * T * period
            t1 = t0 + T * period + pad
            runs = ntr // g
            if g == 1 and args.single_tracers:
                runs = min(ntr, args.single_tracers)
            for j in range(runs):
                # Run j: tracers j*g .. j*g+g-1 of each class that has them all.
                win = os.path.join(work, "window.mill")
                cfg = [dict(name=names[k], type=k, data=win,
                            tracer_ids=tracers[k][j * g:(j + 1) * g])
                       for k in sorted(tracers)
                       if (j + 1) * g <= min(len(tracers[k]), args.tracers_per_class)]
                write_window_dump(frames, win, [i for c in cfg for i in c["tracer_ids"]],
                                  origin + int((t0 - 0.01) / dt), origin + int((t1 + 0.01) / dt))
                for vp in modes:
                    if vp and g not in args.vpept_groups:
                        continue
                    key = "g%d_T%d_w%d_j%d_%s" % (g, T, w, j, "v" if vp else "x")
                    ini = os.path.join(work, key + ".ini")
                    with open(ini, "w") as f:
                        f.write(window_ini(case_dir, meta, mass, diam, cfg, t0, t1, vp, key))
                    out = os.path.join(work, "out")
                    p = subprocess.run([args.peptflow, "power", ini, "-o", out, "--no-bench"],
                                       capture_output=True, text=True, cwd=case_dir)
                    if p.returncode != 0:
                        print("recording_time.py: %s failed: %s" % (key, p.stderr.strip()[-300:]),
                              file=sys.stderr)
                        continue
                    est = read_estimators_csv(os.path.join(out, "estimators.csv"))
                    for (e, cls), (pw, se, i95) in est.items():
                        if cls == "total":
                            continue
                        results.append(dict(T=T, w=w, j=j, g=g, mode="vpept" if vp else "exact",
                                            estimator=e, cls=cls, power=pw, se=se, i95=i95,
                                            t0=t0, t1=t1))
        print("%d tracer(s) per class, T = %d rev: %d windows done" % (g, T, nwin), file=sys.stderr)
    with open(cache + ".tmp", "w") as f:
        json.dump(results, f)
    os.replace(cache + ".tmp", cache)
    return results


def aggregate(results, dem, ref_all):
    """Rows per (mode, estimator, class, T)."""
    # The pooled reference of each data set: the mean over every window and tracer group of
    # the longest T (the whole record of every tracer): what that data converges to.
    tmax = max(r["T"] for r in results)
    pooled = {}
    for r in results:
        if r["T"] == tmax:
            pooled.setdefault((r["mode"], r["estimator"], r["cls"]), []).append(r["power"])
    pooled = {k: sum(v) / len(v) for k, v in pooled.items()}
    groups = {}
    for r in results:
        groups.setdefault((r["mode"], r.get("g", 1), r["estimator"], r["cls"], r["T"]), []).append(r)
    rows = []
    for (mode, g, est, cls, T), rs in sorted(groups.items()):
        d = dem[cls][0]
        ratios = [r["power"] / d for r in rs]
        n = len(ratios)
        m = sum(ratios) / n
        sd = math.sqrt(sum((x - m) ** 2 for x in ratios) / (n - 1)) if n > 1 else float("nan")
        rms = math.sqrt(sum((x - 1) ** 2 for x in ratios) / n)
        ref = ref_all.get((est, cls))
        det = [r for r in rs if r["se"] is not None and r["se"] > 0]
        cov2 = cov95 = cov2p = cov95p = float("nan")
        if det and ref is not None:
            cov2 = sum(abs(r["power"] - ref) <= 2 * r["se"] for r in det) / len(det)
            cov95 = sum(abs(r["power"] - ref) <= r["i95"] for r in det) / len(det)
        pr = pooled.get((mode, est, cls))
        if det and pr is not None:
            cov2p = sum(abs(r["power"] - pr) <= 2 * r["se"] for r in det) / len(det)
            cov95p = sum(abs(r["power"] - pr) <= r["i95"] for r in det) / len(det)
        rows.append(dict(mode=mode, tracers=g, estimator=est, cls=cls, revolutions=T, n=n,
                         mean_ratio=m, sd_ratio=sd, rms_rel_error=rms,
                         ref_all_ratio=(ref / d) if ref is not None else float("nan"),
                         determined=len(det), coverage_2se=cov2, coverage_95=cov95,
                         coverage_2se_pooled=cov2p, coverage_95_pooled=cov95p))
    return rows


def revs_for(rows, mode, est, cls, target=0.05):
    """Revolutions at which the scatter of one tracer's class power reaches ±target,
    from the sd ∝ T^-1/2 fit to the measured points."""
    pts = [(r["revolutions"], r["sd_ratio"] / r["mean_ratio"]) for r in rows
           if r["mode"] == mode and r["tracers"] == 1 and r["estimator"] == est and r["cls"] == cls and
           r["n"] >= 3 and r["mean_ratio"] > 0 and r["sd_ratio"] == r["sd_ratio"]]
    if not pts:
        return float("nan")
    # Least squares of log(sd) = log(a) - 0.5 log(T): a = geometric mean of sd * sqrt(T).
    loga = sum(math.log(s * math.sqrt(T)) for T, s in pts) / len(pts)
    return (math.exp(loga) / target) ** 2


def write_svg(rows, path, mode, classes):
    """Relative scatter of the lever arm and the rising cells per class against T, log-log."""
    W, H, L, B = 640, 420, 70, 50
    ests = ["lever_arm", "cellwise_rising"]
    pts = [(r["revolutions"], r["sd_ratio"] / r["mean_ratio"], r["estimator"], r["cls"])
           for r in rows if r["mode"] == mode and r["tracers"] == 1 and r["estimator"] in ests and r["n"] >= 3 and
           r["mean_ratio"] > 0 and r["sd_ratio"] == r["sd_ratio"] and r["sd_ratio"] > 0]
    if not pts:
        return
    tmin, tmax = min(p[0] for p in pts), max(p[0] for p in pts)
    smin, smax = 0.01, max(1.0, max(p[1] for p in pts))

    def X(t):
        return L + (W - L - 20) * (math.log(t) - math.log(tmin)) / max(1e-9, math.log(tmax / tmin))

    def Y(s):
        return H - B - (H - B - 20) * (math.log(s) - math.log(smin)) / math.log(smax / smin)

    colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"]
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" '
           'font-size="12">' % (W, H), '<rect width="100%" height="100%" fill="white"/>']
    out.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="black"/>' % (L, H - B, W - 20, H - B))
    out.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="black"/>' % (L, 20, L, H - B))
    t = tmin
    while t <= tmax + 1e-9:
        out.append('<text x="%.1f" y="%d" text-anchor="middle">%g</text>' % (X(t), H - B + 16, t))
        t *= 2
    for s in (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0):
        if smin <= s <= smax:
            out.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#ddd"/>' %
                       (L, Y(s), W - 20, Y(s)))
            out.append('<text x="%d" y="%.1f" text-anchor="end">%g %%</text>' %
                       (L - 4, Y(s) + 4, 100 * s))
    out.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#888" stroke-dasharray="4"/>' %
               (L, Y(0.05), W - 20, Y(0.05)))
    out.append('<text x="%d" y="%d" text-anchor="middle">recording time (mill revolutions, one '
               'tracer per class)</text>' % ((L + W) // 2, H - 12))
    out.append('<text x="16" y="%d" transform="rotate(-90 16 %d)" text-anchor="middle">scatter '
               'of the class power (sd / mean)</text>' % (H // 2, H // 2))
    k = 0
    for est in ests:
        for ci, cls in enumerate(classes):
            line = sorted((p[0], p[1]) for p in pts if p[2] == est and p[3] == cls)
            if not line:
                continue
            c = colours[ci % len(colours)]
            dash = "" if est == "lever_arm" else ' stroke-dasharray="6 3"'
            out.append('<polyline fill="none" stroke="%s" stroke-width="2"%s points="%s"/>' %
                       (c, dash, " ".join("%.1f,%.1f" % (X(a), Y(b)) for a, b in line)))
            out.append('<text x="%d" y="%d" fill="%s">%s %s</text>' %
                       (W - 190, 36 + 16 * k, c, cls, est))
            k += 1
    out.append("</svg>")
    with open(path + ".tmp", "w") as f:
        f.write("\n".join(out) + "\n")
    os.replace(path + ".tmp", path)


def write_md(rows, path, case, meta, dem, ref_all, modes, classes):
    md = ["# How long to record: error per class against observation time", "",
          "Made by `scripts/dem/recording_time.py` from the long LIGGGHTS case `%s` (see "
          "docs/dem.md): mill D = %g m, %.0f%% of critical speed, slice %g mm%s, %.1f s of "
          "rotation after a %g s start-up. One tracer per class is followed for T mill "
          "revolutions in disjoint windows; ratios are to the class's DEM shell power (its share "
          "of the shell torque over the whole run)." %
          (case, meta["D"], 100 * meta["speed"], 1000 * meta["L"],
           " closed by end walls" if int(meta.get("end_walls", 0)) else "",
           meta["rotate"] - ARGS.discard, ARGS.discard), ""]
    md += ["| class | DEM shell power (W) | " + " | ".join(
        "%s all beads / DEM" % e for e in ("lever_arm", "cellwise_rising")) + " |",
        "|---|---:|---:|---:|"]
    for cls in classes:
        md.append("| %s | %.4f ± %.4f | %.3f | %.3f |" % (
            cls, dem[cls][0], dem[cls][1],
            ref_all.get(("lever_arm", cls), float("nan")) / dem[cls][0],
            ref_all.get(("cellwise_rising", cls), float("nan")) / dem[cls][0]))
    md.append("")
    for mode, g in [(m, g) for m in modes for g in ARGS.groups]:
        label = ("exact DEM path (ideal PEPT)" if mode == "exact" else "virtual PEPT") + \
            ", %d tracer%s per class" % (g, "" if g == 1 else "s")
        sel = [r for r in rows if r["mode"] == mode and r["tracers"] == g]
        if not sel:
            continue
        md += ["## %s" % label, "",
               "mean ± sd: the ratio to the DEM class power over windows (and tracer groups); "
               "RMS: root-mean-square relative error; cover ±2σ / 95 %: share of the windows "
               "whose reported ±2σ / 95 % interval covers the estimator's all-bead value of the "
               "whole run (over the n_det windows whose error is determined); pooled: the same "
               "around this data's own mean over every tracer's whole record (what it converges "
               "to, its bias included).", "",
               "| estimator | class | T (rev) | n | mean ± sd | RMS | n_det | cover ±2σ | "
               "cover 95 % | pooled ±2σ | pooled 95 % |",
               "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in sel:
            md.append("| %s | %s | %d | %d | %.3f ± %.3f | %.3f | %d | %s |" % (
                r["estimator"], r["cls"], r["revolutions"], r["n"], r["mean_ratio"],
                r["sd_ratio"], r["rms_rel_error"], r["determined"], " | ".join(
                    "—" if r[c] != r[c] else "%.0f %%" % (100 * r[c])
                    for c in ("coverage_2se", "coverage_95", "coverage_2se_pooled",
                              "coverage_95_pooled"))))
        md.append("")
        if g == 1:
            md += ["Recording time for ±5 %% (one standard deviation of one tracer's class "
                   "power, sd ∝ T^-1/2 fitted to T ≥ 1 rev), %s:" % label, ""]
            for est in ("lever_arm", "cellwise_rising", "energy"):
                md.append("- %s: %s" % (est, ", ".join(
                    "%s %.0f rev (%.0f s)" % (cls, revs_for(rows, mode, est, cls),
                                              revs_for(rows, mode, est, cls) * meta["period_s"])
                    for cls in classes)))
            md.append("")
        tot = [r for r in sel if r["determined"] > 0]
        n = sum(r["determined"] for r in tot)
        if n:
            c2 = sum(r["coverage_2se"] * r["determined"] for r in tot) / n
            c95 = sum(r["coverage_95"] * r["determined"] for r in tot) / n
            c2p = sum(r["coverage_2se_pooled"] * r["determined"] for r in tot) / n
            c95p = sum(r["coverage_95_pooled"] * r["determined"] for r in tot) / n
            md += ["Coverage over all estimators, classes and T (%d windows with a determined "
                   "error): around the all-bead value ±2σ %.1f %%, 95 %% interval %.1f %%; "
                   "around the pooled value ±2σ %.1f %%, 95 %% interval %.1f %%." %
                   (n, 100 * c2, 100 * c95, 100 * c2p, 100 * c95p)]
            for est in ESTIMATORS:
                te = [r for r in tot if r["estimator"] == est]
                ne = sum(r["determined"] for r in te)
                if ne:
                    md.append("- %s (%d windows): all-bead value ±2σ %.1f %%, 95 %% %.1f %%; "
                              "pooled ±2σ %.1f %%, 95 %% %.1f %%" % ((est, ne) + tuple(
                                  100 * sum(r[c] * r["determined"] for r in te) / ne
                                  for c in ("coverage_2se", "coverage_95", "coverage_2se_pooled",
                                            "coverage_95_pooled"))))
            md.append("")
    with open(path + ".tmp", "w") as f:
        f.write("\n".join(md))
    os.replace(path + ".tmp", path)


def main(argv):
    global ARGS
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("case")
    ap.add_argument("--peptflow", required=True)
    ap.add_argument("--out", required=True, help="output prefix: OUT.md, OUT.csv, OUT.svg")
    ap.add_argument("--revs", default="1,2,4,8,16")
    ap.add_argument("--tracers-per-class", type=int, default=12)
    ap.add_argument("--discard", type=float, default=1.0)
    ap.add_argument("--groups", default="1,3",
                    help="tracers per class in one experiment (3: jackknife error bars)")
    ap.add_argument("--vpept-groups", default="3",
                    help="the tracer groups also run through virtual PEPT")
    ap.add_argument("--no-vpept", action="store_true")
    ap.add_argument("--rerun", action="store_true")
    ap.add_argument("--single-tracers", type=int, default=0,
                    help="one-tracer runs only for the first N candidates (default: all)")
    ap.add_argument("--work", help="directory of the window runs and results.json "
                    "(default CASE_DIR/recording)")
    args = ap.parse_args(argv)
    args.revs = [int(v) for v in args.revs.split(",")]
    args.groups = [int(v) for v in args.groups.split(",")]
    args.vpept_groups = [int(v) for v in args.vpept_groups.split(",")]
    args.peptflow = os.path.abspath(args.peptflow)
    ARGS = args
    case_dir = os.path.abspath(args.case)
    with open(os.path.join(case_dir, "case.json")) as f:
        meta = json.load(f)
    mass, diam, tracers = validate.class_contents(case_dir, meta)
    validate.write_torque_csv(case_dir, meta, os.path.join(case_dir, "torque.csv"))
    names = {k: "%gmm" % diam[k] for k in sorted(mass)}
    classes = [names[k] for k in sorted(mass)]
    with open(os.path.join(case_dir, "out_all", "summary.json")) as f:
        summary = json.load(f)
    ref_all = {(e, cls): v["power_W"] for e in ESTIMATORS
               for cls, v in summary["estimators"][e].get("per_class", {}).items()}
    dem = {names[k]: v for k, v in
           validate.dem_class_powers(case_dir, meta, summary["measured"]).items()}
    results = run_windows(args, case_dir, meta, mass, diam, tracers, names)
    rows = aggregate(results, dem, ref_all)
    with open(args.out + ".csv.tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        for r in rows:
            w.writerow(r)
    os.replace(args.out + ".csv.tmp", args.out + ".csv")
    modes = ["exact"] + ([] if args.no_vpept else ["vpept"])
    write_md(rows, args.out + ".md", os.path.basename(case_dir), meta, dem, ref_all, modes,
             classes)
    write_svg(rows, args.out + ".svg", "exact", classes)
    return 0


ARGS = None

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
