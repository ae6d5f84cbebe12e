"""What Jupyter (and any IPython display) shows of peptflow's results.

* :class:`Figure`: one SVG figure (``_repr_svg_``); ``save(path)`` writes it atomically.
* :class:`PowerResult`: what :func:`peptflow.power` returns, the summary.json dict itself
  (``result["estimators"]["lever_arm"]["power_W"]`` as before) with ``_repr_html_`` (the
  measured power against every estimator, the operating regime and the power figure) and
  ``figures``: the report's figures (power against the measurement; occupancy, velocity and
  cell-power maps per class and for the whole charge), the same SVG as report.html.
* :func:`table_html`: the HTML of a :class:`peptflow.Table` (``Table._repr_html_``): its
  kind, size, columns and first and last rows.
"""
from __future__ import annotations

import html as _html
import os as _os
import re as _re
import tempfile as _tempfile
from typing import List, Optional

import numpy as _np

_SVG = _re.compile(r"<svg\b.*?</svg>", _re.S)
_TITLE = _re.compile(r"<text\b[^>]*font-weight=\"bold\"[^>]*>(.*?)</text>", _re.S)


class Figure:
    """An SVG figure: ``title``, ``svg`` (one complete <svg> element, self-contained)."""

    def __init__(self, svg: str, title: str = ""):
        if not svg.lstrip().startswith("<svg"):
            raise ValueError("Figure: expected an <svg> element")
        self.svg = svg
        self.title = title

    def _repr_svg_(self) -> str:
        return self.svg

    def __repr__(self) -> str:
        return f"peptflow.Figure({self.title!r}, {len(self.svg)} bytes of SVG)"

    def save(self, path) -> None:
        """Writes the figure as an .svg file; the file appears only when complete."""
        path = _os.fspath(path)
        folder = _os.path.dirname(_os.path.abspath(path))
        fd, tmp = _tempfile.mkstemp(prefix=f".{_os.path.basename(path)}.tmp-", dir=folder)
        try:
            with _os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(self.svg)
            _os.replace(tmp, path)
        except BaseException:
            if _os.path.exists(tmp):
                _os.unlink(tmp)
            raise


def figures_of_report(report_html: str) -> List[Figure]:
    """The figures of a report page, in page order, titled as drawn."""
    out = []
    for m in _SVG.finditer(report_html):
        t = _TITLE.search(m.group(0))
        out.append(Figure(m.group(0), _html.unescape(t.group(1)) if t else ""))
    return out


def _num(v, fmt: str = "{:.3f}") -> str:
    return "&ndash;" if v is None else fmt.format(v)


class PowerResult(dict):
    """The power chain's summary (summary.json as a dict) with its report's figures."""

    def __init__(self, summary: dict, report_html: str = ""):
        super().__init__(summary)
        self.report_html = report_html
        self.figures: List[Figure] = figures_of_report(report_html)

    def figure(self, title: str) -> Figure:
        """The first figure whose title contains ``title`` (e.g. "occupancy", "6mm: cell")."""
        for f in self.figures:
            if title in f.title:
                return f
        raise KeyError(f"no figure titled like '{title}' (titles: {[f.title for f in self.figures]})")

    def _repr_html_(self) -> str:
        m = self.get("measured", {})
        rows = []
        for name, e in self.get("estimators", {}).items():
            if not e.get("computed", e.get("power_W") is not None):
                continue
            p, s = e.get("power_W"), e.get("stderr_W")
            ratio = (p / m["net_power_W"]) if (p is not None and m.get("net_power_W")) else None
            agrees = {True: "yes", False: "no"}.get(e.get("agrees"), "&ndash;")
            rows.append(f"<tr><td style=\"text-align:left\">{_html.escape(name)}</td>"
                        f"<td>{_num(p)}</td><td>{_num(s)}</td><td>{_num(ratio)}</td>"
                        f"<td>{agrees}</td></tr>")
        r = self.get("regime", {})
        regime = (f"<p>{_num(r.get('fraction_of_critical'))} of critical speed, Froude number "
                  f"{_num(r.get('froude'), '{:.4f}')}, filling degree "
                  f"{_num(r.get('filling_degree'))}</p>") if r else ""
        head = (f"<p><b>peptflow power</b>: measured net power {_num(m.get('net_power_W'))} "
                f"&plusmn; {_num(m.get('stderr_W'))} W</p>")
        table = ("<table><thead><tr><th style=\"text-align:left\">estimator</th><th>power (W)"
                 "</th><th>stderr (W)</th><th>/ measured</th><th>agrees (2&sigma;)</th></tr>"
                 "</thead><tbody>" + "".join(rows) + "</tbody></table>")
        fig = self.figures[0].svg if self.figures else ""
        more = (f"<p>{len(self.figures) - 1} more figures in <code>.figures</code></p>"
                if len(self.figures) > 1 else "")
        return f"<div class=\"peptflow-power\">{head}{table}{regime}{fig}{more}</div>"


def table_html(kind: str, data: _np.ndarray, columns: List[str], column, rows: int = 5) -> str:
    """HTML of a table: caption with kind and size, the first and last ``rows`` rows."""
    n = len(data)
    shown = list(range(n)) if n <= 2 * rows else list(range(rows)) + [-1] + list(range(n - rows, n))
    cols = [column(c) for c in columns]
    head = "".join(f"<th>{_html.escape(c)}</th>" for c in columns)
    body = []
    for i in shown:
        if i < 0:
            body.append("<tr>" + "<td>&hellip;</td>" * (len(columns) + 1) + "</tr>")
            continue
        cells = "".join(f"<td>{v:.6g}</td>" for v in (col[i] for col in cols))
        body.append(f"<tr><th>{i}</th>{cells}</tr>")
    caption = f"peptflow.Table: {kind}, {n} rows &times; {len(columns)} columns"
    return (f"<table class=\"peptflow-table\"><caption>{caption}</caption><thead><tr><th></th>"
            f"{head}</tr></thead><tbody>{''.join(body)}</tbody></table>")
