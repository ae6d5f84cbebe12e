"""The campaign report: power against the campaign's x factor, from each run's summary.json.

write(campaign, out) reads OUT/runs/NAME/summary.json of every run and writes, each through a
temporary file renamed into place:
  - OUT/campaign.json: per run its factors, the measured net power and every estimator (total
    and per class) with its standard error and 95 % half-width, the regime;
  - OUT/campaign.csv: the same, one row a run (RFC 4180 quoting);
  - OUT/campaign.html: one page with SVG plots (measured net power and every estimator against
    x with 95 % interval bars; the recommended lever arm per class) and the table.
Each bar is the run's own 95 % interval (t_{0.975,dof} se, the `interval95_W` of its
summary.json); a summary.json from before those keys shows +-2 se, and the page names such runs.
Runs without results are listed as missing (the page says so); none is invented.
"""
import csv
import html
import io
import json
import math
import os

from campaign import CampaignError, write_atomic

COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22"]


def half_width(d, rows_2se, run):
    """The 95 % half-width of d (a summary.json entry): its interval95_W, else 2 se (an older
    summary.json; the run is recorded in rows_2se), else None (not determined)."""
    if "interval95_W" in d:
        return d["interval95_W"]
    if d.get("stderr_W") is None:
        return None
    rows_2se.add(run)
    return 2 * d["stderr_W"]


def entry(p, se, u):
    return {"power_W": p, "stderr_W": se, "interval95_W": u}


KEYS = ("power_W", "stderr_W", "interval95_W")


def collect(c, out):
    rows, missing, rows_2se = [], [], set()
    for run in c.runs:
        path = os.path.join(out, "runs", run.name, "summary.json")
        try:
            with open(path) as f:
                s = json.load(f)
        except FileNotFoundError:
            missing.append(run.name)
            continue
        except ValueError as e:
            raise CampaignError(f"{path}: not a summary.json: {e}")
        m = s.get("measured", {})
        row = {"run": run.name, "factors": run.factors,
               "measured_W": m.get("net_power_W"), "measured_stderr_W": m.get("stderr_W"),
               "measured_interval95_W": half_width(m, rows_2se, run.name),
               "speed_rpm": s.get("regime", {}).get("speed_rpm"),
               "fraction_of_critical": s.get("regime", {}).get("fraction_of_critical"),
               "filling_degree": s.get("regime", {}).get("filling_degree"),
               "estimators": {}, "per_class": {}}
        head = s.get("headline", {})
        for name, e in s.get("estimators", {}).items():
            if not e.get("computed"):
                continue
            u = half_width({**e, **head[name]} if name in head else e, rows_2se, run.name)
            row["estimators"][name] = entry(e["power_W"], e.get("stderr_W"), u)
            for cls, v in e.get("per_class", {}).items():
                if v.get("power_W") is not None:
                    row["per_class"].setdefault(cls, {})[name] = entry(
                        v["power_W"], v.get("stderr_W"), half_width(v, rows_2se, run.name))
        rows.append(row)
    return rows, missing, sorted(rows_2se)


def nice_ticks(lo, hi, n=5):
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        lo, hi = (lo - 1, hi + 1) if math.isfinite(lo) else (0, 1)
    step = 10 ** math.floor(math.log10((hi - lo) / n))
    for m in (1, 2, 5, 10):
        if (hi - lo) / (step * m) <= n:
            step *= m
            break
    first = math.floor(lo / step) * step
    return [first + i * step for i in range(int(math.ceil((hi - first) / step)) + 1)]


def plot_svg(series, xlabel, ylabel, title):
    """series: [(label, [(x, y, half-width or None)])]: bars y +- half-width."""
    w, h, l, r, t, b = 640, 380, 70, 170, 30, 50
    pts = [(x, y, s or 0.0) for _, p in series for x, y, s in p if y is not None]
    if not pts:
        return f"<p>{html.escape(title)}: no data.</p>"
    xs = [p[0] for p in pts]
    ylo = min(p[1] - p[2] for p in pts)
    yhi = max(p[1] + p[2] for p in pts)
    xt, yt = nice_ticks(min(xs), max(xs)), nice_ticks(min(0.0, ylo), yhi)
    x0, x1, y0, y1 = xt[0], xt[-1], yt[0], yt[-1]

    def sx(x):
        return l + (x - x0) / (x1 - x0) * (w - l - r)

    def sy(y):
        return h - b - (y - y0) / (y1 - y0) * (h - t - b)

    o = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
         f'viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">',
         f'<text x="{l}" y="18" font-weight="bold">{html.escape(title)}</text>',
         f'<rect x="{l}" y="{t}" width="{w - l - r}" height="{h - t - b}" fill="none" stroke="#000"/>']
    for v in xt:
        o.append(f'<line x1="{sx(v):.1f}" x2="{sx(v):.1f}" y1="{h - b}" y2="{h - b + 5}" stroke="#000"/>'
                 f'<text x="{sx(v):.1f}" y="{h - b + 18}" text-anchor="middle">{v:g}</text>')
    for v in yt:
        o.append(f'<line x1="{l - 5}" x2="{w - r}" y1="{sy(v):.1f}" y2="{sy(v):.1f}" stroke="#ddd"/>'
                 f'<text x="{l - 8}" y="{sy(v) + 4:.1f}" text-anchor="end">{v:g}</text>')
    o.append(f'<text x="{(l + w - r) / 2}" y="{h - 10}" text-anchor="middle">{html.escape(xlabel)}</text>')
    o.append(f'<text transform="translate(16 {(t + h - b) / 2}) rotate(-90)" '
             f'text-anchor="middle">{html.escape(ylabel)}</text>')
    dx = (w - l - r) * 0.006
    for k, (label, p) in enumerate(series):
        col = COLOURS[k % len(COLOURS)]
        off = (k - (len(series) - 1) / 2) * dx  # side by side at the same x
        p = sorted(q for q in p if q[1] is not None)
        if len(p) > 1:
            path = " ".join(f"{sx(x) + off:.1f},{sy(y):.1f}" for x, y, _ in p)
            o.append(f'<polyline points="{path}" fill="none" stroke="{col}" stroke-width="1"/>')
        for x, y, s in p:
            if s:
                o.append(f'<line x1="{sx(x) + off:.1f}" x2="{sx(x) + off:.1f}" y1="{sy(y - s):.1f}" '
                         f'y2="{sy(y + s):.1f}" stroke="{col}"/>')
            o.append(f'<circle cx="{sx(x) + off:.1f}" cy="{sy(y):.1f}" r="3.5" fill="{col}"/>')
        ly = t + 14 + 18 * k
        o.append(f'<circle cx="{w - r + 14}" cy="{ly - 4}" r="4" fill="{col}"/>'
                 f'<text x="{w - r + 24}" y="{ly}">{html.escape(label)}</text>')
    o.append("</svg>")
    return "\n".join(o)


def table_columns(c, rows):
    estimators = sorted({e for r in rows for e in r["estimators"]})
    classes = sorted({k for r in rows for k in r["per_class"]})
    cols = ["run"] + c.factors + ["mill_speed_rpm", "fraction_of_critical", "filling_degree",
                                  "measured_W", "measured_stderr_W", "measured_interval95_W"]
    for e in estimators:
        cols += [f"{e}_W", f"{e}_stderr_W", f"{e}_interval95_W"]
    for k in classes:
        cols += [f"{k}_lever_arm_W", f"{k}_lever_arm_stderr_W", f"{k}_lever_arm_interval95_W"]
    return cols, estimators, classes


def flat(row, c, estimators, classes):
    v = [row["run"]] + [row["factors"][f] for f in c.factors]
    v += [row["speed_rpm"], row["fraction_of_critical"], row["filling_degree"], row["measured_W"],
          row["measured_stderr_W"], row["measured_interval95_W"]]
    for e in estimators:
        v += [row["estimators"].get(e, {}).get(key) for key in KEYS]
    for k in classes:
        v += [row["per_class"].get(k, {}).get("lever_arm", {}).get(key) for key in KEYS]
    return v


def write(c, out):
    rows, missing, rows_2se = collect(c, out)
    if not rows:
        raise CampaignError(f"{out}/runs: no run of {c.path} has results yet")
    cols, estimators, classes = table_columns(c, rows)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for row in rows:
        w.writerow(["" if x is None else x for x in flat(row, c, estimators, classes)])
    doc = {"campaign": c.name, "file": os.path.abspath(c.path), "factors": c.factors, "x": c.x,
           "runs": rows, "missing": missing}
    x = c.x or "run index"

    def xval(i, row):
        return row["factors"][c.x] if c.x else float(i)

    total = [("measured (torque log)", [(xval(i, r), r["measured_W"], r["measured_interval95_W"])
                                        for i, r in enumerate(rows)])]
    for e in estimators:
        total.append((e + (" (recommended)" if e == "lever_arm" else ""),
                      [(xval(i, r), r["estimators"][e]["power_W"],
                        r["estimators"][e]["interval95_W"])
                       for i, r in enumerate(rows) if e in r["estimators"]]))
    per_class = [(k, [(xval(i, r), r["per_class"][k]["lever_arm"]["power_W"],
                       r["per_class"][k]["lever_arm"]["interval95_W"]) for i, r in enumerate(rows)
                      if "lever_arm" in r["per_class"].get(k, {})]) for k in classes]
    head = "".join(f"<th>{html.escape(col)}</th>" for col in cols)
    body = "".join("<tr>" + "".join(
        f"<td>{'' if v is None else html.escape(f'{v:.4g}' if isinstance(v, float) else str(v))}</td>"
        for v in flat(r, c, estimators, classes)) + "</tr>\n" for r in rows)
    note = (f"<p><b>Missing:</b> no results yet for {html.escape(', '.join(missing))}.</p>"
            if missing else "")
    if rows_2se:
        note += (f"<p><b>Older results:</b> the summary.json of {html.escape(', '.join(rows_2se))} "
                 "has no 95 % intervals; its bars are &plusmn;2 standard errors.</p>")
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(c.name or 'campaign')}</title>
<style>body{{font-family:sans-serif;max-width:1000px;margin:2em auto}}
table{{border-collapse:collapse;font-size:12px}}td,th{{border:1px solid #ccc;padding:2px 5px}}</style>
</head><body>
<h1>Campaign: {html.escape(c.name or os.path.basename(c.path))}</h1>
<p>{len(rows)} of {len(c.runs)} runs with results; factors: {html.escape(', '.join(c.factors))}.
Error bars are each run's 95 % intervals (t<sub>0.975,&nu;</sub>&middot;se with the estimate's
degrees of freedom; measured: the torque log's blocks; estimators: time blocks or the jackknife over
tracers), as in each run's report.html.</p>
{note}
<h2>Net power against {html.escape(x)}</h2>
{plot_svg(total, x, "net power (W)", "Net power: measured and every estimator")}
<h2>Per size class (lever arm)</h2>
{plot_svg(per_class, x, "power (W)", "Lever-arm power per size class")}
<h2>Table</h2>
<table><tr>{head}</tr>
{body}</table>
</body></html>
"""
    os.makedirs(out, exist_ok=True)
    paths = [os.path.join(out, n) for n in ("campaign.html", "campaign.csv", "campaign.json")]
    write_atomic(paths[0], page)
    write_atomic(paths[1], buf.getvalue())
    write_atomic(paths[2], json.dumps(doc, indent=2) + "\n")
    return paths
