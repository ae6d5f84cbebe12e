"""peptflow: Positron Emission Particle Tracking for tumbling mills, from Python.

The heavy lifting is done by the C++ library (module ``peptflow._core``); this layer gives
the results a small table type and parses the power summary.

Arrays: LoRs are ``(n, 7)`` float64 arrays with columns t, x1, y1, z1, x2, y2, z2 (ms, mm,
camera frame) - pept's LineData layout; locations are ``(n, 6)`` arrays t, x, y, z, error,
n_used plus named extra columns (tracer, vx, vy, vz in mm/ms = m/s, cluster, origin, ...).
A C-contiguous float64 LoR array is read in place by :func:`reconstruct`; every array the
library returns is its own buffer handed over without a copy.

Errors: :class:`Error` and its subclasses :class:`InputError` (also a ValueError; bad
content of a file, named with its line or byte offset), :class:`OptionError` (also a
ValueError; an option with an unusable value, named) and :class:`IoError` (also an
OSError). Their messages are the ones the ``peptflow`` command line prints.
"""
from __future__ import annotations

import json as _json
import os as _os
from typing import Dict, Iterable, Optional, Sequence, Union

import numpy as _np

from . import _core, _interop, _notebook
from ._core import Error, InputError, IoError, OptionError
from ._notebook import Figure, PowerResult

__version__ = _core.__version__
__all__ = [
    "Error", "InputError", "IoError", "OptionError", "Table", "Figure", "PowerResult",
    "LOR_COLUMNS", "LOCATION_COLUMNS", "from_pept", "formats", "read_lors", "read_locations", "probe", "write_csv", "reconstruct",
    "reconstruct_options", "track", "bin", "power", "simulate", "write_vtp",
]

LOR_COLUMNS = _interop.LOR_COLUMNS
LOCATION_COLUMNS = _interop.LOCATION_COLUMNS

PathLike = Union[str, "_os.PathLike[str]"]


class Table:
    """Rows of LoRs or locations: ``data`` (n, 7) or (n, 6) float64 plus ``extras``.

    ``table["x"]`` is a column (a view for core columns), ``numpy.asarray(table)`` the core
    block, ``table.columns`` every column name, ``table.to_structured()`` a numpy
    structured array (a copy) with every column. Shaped like pept's objects:
    ``table.lines`` (LoRs) / ``table.points`` (locations) is every column as one array in
    ``columns`` order, ``table.to_pept()`` a pept.LineData / PointData (needs pept), and
    ``Table.from_pept(obj)`` reads anything with ``.lines`` / ``.points`` and ``.columns``.
    In a notebook a table shows as HTML (its first and last rows).
    """

    def __init__(self, data: _np.ndarray, extras: Optional[Dict[str, _np.ndarray]] = None,
                 kind: Optional[str] = None):
        data = _interop.numbers(data, "Table data")
        if data.ndim != 2 or data.shape[1] not in (6, 7):
            raise ValueError(f"Table data: expected an (n, 6) or (n, 7) array, got shape "
                             f"{data.shape}")
        self.data = data
        self.kind = kind or ("lors" if data.shape[1] == 7 else "locations")
        self.extras = {}
        for name, col in dict(extras or {}).items():
            col = _interop.numbers(col, f"Table extras['{name}']")
            if col.shape != (len(data),):
                raise ValueError(f"Table extras['{name}']: expected {len(data)} values (one per "
                                 f"row), got shape {col.shape}")
            self.extras[name] = col

    @property
    def core_columns(self) -> Sequence[str]:
        return LOR_COLUMNS if self.kind == "lors" else LOCATION_COLUMNS

    @property
    def columns(self) -> list:
        return list(self.core_columns) + list(self.extras)

    def __len__(self) -> int:
        return len(self.data)

    def __getitem__(self, name: str) -> _np.ndarray:
        if name in self.extras:
            return self.extras[name]
        return self.data[:, list(self.core_columns).index(name)]

    def __array__(self, dtype=None, copy=None):
        return self.data if dtype is None else self.data.astype(dtype)

    def __repr__(self) -> str:
        return f"peptflow.Table({self.kind}, {len(self)} rows, columns={self.columns})"

    def to_structured(self) -> _np.ndarray:
        out = _np.empty(len(self), dtype=[(c, _np.float64) for c in self.columns])
        for c in self.columns:
            out[c] = self[c]
        return out

    def _joined(self, kind: str) -> _np.ndarray:
        if self.kind != kind:
            other = "points" if kind == "lors" else "lines"
            raise AttributeError(f"a {self.kind} Table has .{other}, not "
                                 f".{'lines' if kind == 'lors' else 'points'}")
        return _interop.joined(self.data, self.extras, self.columns)

    @property
    def lines(self) -> _np.ndarray:
        """LoRs: every column as one (n, 7 + extras) array in ``columns`` order (pept's
        LineData.lines); the core block itself when there are no extras."""
        return self._joined("lors")

    @property
    def points(self) -> _np.ndarray:
        """Locations: every column as one (n, 6 + extras) array in ``columns`` order
        (pept's PointData.points); the core block itself when there are no extras."""
        return self._joined("locations")

    def to_pept(self, **kwargs):
        """A pept.LineData (LoRs) or pept.PointData (locations) with every column, named;
        keyword arguments (``sample_size``, ``overlap``) go to pept. Needs pept installed."""
        return _interop.to_pept(self.kind, _interop.joined(self.data, self.extras, self.columns),
                                self.columns, **kwargs)

    @classmethod
    def from_pept(cls, obj) -> "Table":
        """A Table of an object shaped like pept.LineData / pept.PointData (``.lines`` or
        ``.points`` and ``.columns``; docs/formats-pept.md's column mapping)."""
        data, extras, kind = _interop.split_pept(obj)
        return cls(data, extras, kind)

    def _repr_html_(self) -> str:
        return _notebook.table_html(self.kind, self.data, self.columns, self.__getitem__)


def from_pept(obj) -> Table:
    """A Table of a pept.LineData / pept.PointData, or of anything shaped like one."""
    return Table.from_pept(obj)


def _table(result, kind: str) -> Table:
    data, extras = result
    return Table(data, extras, kind)


def _paths(paths) -> list:
    if isinstance(paths, (str, bytes, _os.PathLike)):
        return [_os.fspath(paths)]
    return [_os.fspath(p) for p in paths]


def _core_and_extras(rows, columns: int):
    if isinstance(rows, Table):
        return rows.data, rows.extras
    if _interop.pept_kind(rows) is not None:  # pept.LineData / PointData, or shaped like them
        data, extras, _ = _interop.split_pept(rows)
        if data.shape[1] != columns:
            want = "LoRs (.lines)" if columns == 7 else "locations (.points)"
            raise ValueError(f"{type(rows).__name__}: expected {want}")
        return data, extras
    what = "lors" if columns == 7 else "locations"
    if not isinstance(rows, _np.ndarray):
        rows = _interop.numbers(rows, what)
    if rows.ndim != 2 or rows.shape[1] != columns:
        raise ValueError(f"{what}: expected a Table or an (n, {columns}) array, got shape "
                         f"{rows.shape}")
    return rows, {}


def formats() -> list:
    """The names `format=` takes, with what each reads: [(name, summary), ...] (the CLI's
    `--format` list, from the same table in the library)."""
    return _core.formats()


def read_lors(paths, format: str = "auto") -> Table:
    """Reads LoRs (ADAC, Birmingham, GATE, ECAT HR++, CSV, HDF5...; `format` a name of
    formats(), "auto" to detect)."""
    return _table(_core.read_lors(_paths(paths), format), "lors")


def read_locations(paths, format: str = "auto") -> Table:
    """Reads locations or trajectories (CSV, also pept's PointData files; HDF5; track/ctrack
    `.a` files; `format` a name of formats())."""
    return _table(_core.read_locations(_paths(paths), format), "locations")


def probe(path: PathLike) -> dict:
    """Format, kind ("lors"/"locations"), columns and attributes of a file."""
    return _core.probe(_os.fspath(path))


def write_csv(table: Table, path: PathLike, dialect: str = "standard") -> None:
    """Writes a table (or a pept.LineData / PointData) as CSV (by extension: .csv; .h5 writes
    HDF5). ``dialect="pept"`` writes the space-separated layout that ``pept.read_csv`` reads
    back (docs/formats-pept.md)."""
    if not isinstance(table, Table):
        table = Table.from_pept(table)
    if table.kind == "lors":
        _core.write_lors(table.data, _os.fspath(path), dialect)
    else:
        _core.write_locations(table.data, table.extras, _os.fspath(path), dialect)


def reconstruct(lors, method: str = "birmingham", tof_dt=None, **options) -> Table:
    """Tracer locations from LoRs (a Table or an (n, 7) array, read in place when it is
    C-contiguous float64). ``method``: "birmingham", "robust" or "multi" (several tracers;
    adds the column ``cluster``). Other keywords are the options of
    ``reconstruct_options()``, named as ``peptflow reconstruct``'s flags with underscores
    and as an experiment file's [reconstruct] keys: ``sample_size``, ``overlap``,
    ``time_window_ms``, ``fopt``, ``threads``, ``tracers``, ``tof_fwhm_ps``, ... Time of
    flight (``tof_fwhm_ps`` > 0, Birmingham and robust): ``tof_dt`` is t2 - t1 (ms) of every
    LoR, by default the column ``tof_dt`` of a Table (read_lors of pept's t1 ... t2 columns,
    or simulate(tof_fwhm_ps=...)). The GIL is released while it runs."""
    data, extras = _core_and_extras(lors, 7)
    if tof_dt is None and extras:
        tof_dt = extras.get("tof_dt")
    return _table(_core.reconstruct(data, method=method, tof_dt=tof_dt, **options), "locations")


def reconstruct_options() -> list:
    """The reconstruction options: a dict (name, type, default, unit, help) for each."""
    return _core.reconstruct_options()


def track(locations, expected_tracers: int = 0, max_gap_ms: float = 50.0,
          max_speed_m_s: float = 5.0, max_error_mm: Optional[float] = None,
          velocity_window: int = 11, compute_velocity: bool = True) -> Table:
    """Tracer ids (``tracer``), filters and velocities (``vx, vy, vz`` in m/s)."""
    data, extras = _core_and_extras(locations, 6)
    expected_tracers = _interop.count(expected_tracers, "expected_tracers")
    max_gap_ms = _interop.real(max_gap_ms, "max_gap_ms", positive=True)
    max_speed_m_s = _interop.real(max_speed_m_s, "max_speed_m_s", positive=True)
    if max_error_mm is not None:
        max_error_mm = _interop.real(max_error_mm, "max_error_mm", positive=True)
    velocity_window = _interop.count(velocity_window, "velocity_window", 1)
    if not isinstance(compute_velocity, (bool, _np.bool_)):
        raise TypeError(f"compute_velocity: expected True or False, got {compute_velocity!r}")
    return _table(_core.track(data, extras, expected_tracers, max_gap_ms, max_speed_m_s,
                              max_error_mm, velocity_window, compute_velocity), "locations")


def bin(config: PathLike) -> Dict[str, dict]:
    """The Eulerian cell fields of every size class of an experiment file (as ``peptflow
    bin``): {class: {"cell", "ir", "it", "x_mm", "y_mm", "area_mm2", "f", "mass_kg", "vx",
    "vy", "vz", "vt", "vr", "speed", "omega", "samples", "passes": arrays per cell (the
    columns of cells.csv, docs/cells.md), ...}}."""
    return _core.bin_config(_os.fspath(config))


def power(config: PathLike, report_dir: Optional[PathLike] = None,
          vtk_dir: Optional[PathLike] = None) -> PowerResult:
    """Runs the mill-power chain of an experiment file (as ``peptflow power``) and returns
    its summary (the content of summary.json) as a dict, a :class:`PowerResult` that also
    holds the report's figures (``.figures``, SVG) and shows as HTML in a notebook.
    ``report_dir``: also write summary.json, report.html, estimators.csv and cells.csv
    there; ``vtk_dir``: also write the cell fields with per-cell power as grid.vtu for
    ParaView."""
    text, report_html = _core.power(_os.fspath(config),
                                    None if report_dir is None else _os.fspath(report_dir),
                                    None if vtk_dir is None else _os.fspath(vtk_dir))
    return PowerResult(_json.loads(text), report_html)


def simulate(tracers: Iterable[str] = ("circle",), duration_ms: Optional[float] = None,
             max_lors: Optional[int] = None, seed: int = 1, lor_rate_per_s: float = 20000.0,
             blur_fwhm_mm: Optional[float] = None, scatter_fraction: float = 0.1,
             random_fraction: float = 0.1, threads: int = 1, camera: str = "faces",
             tof_fwhm_ps: float = 0.0) -> Table:
    """Synthetic LoRs of a scene seen by a camera (extra column ``origin``: k > 0 true LoR
    of tracer k, < 0 scattered, 0 random). Tracers as in ``peptflow simulate --tracer``,
    e.g. "circle centre=300,250,300 radius=60 rev_per_s=1" or "static
    position=300,250,300". ``camera``: "faces" (the standard two-face camera, its frame's
    field of view is [0, 600] x [0, 500] x [0, 600] mm) or "ring" (the Siemens ECAT HR++
    ring, centred on its axis: e.g. "circle centre=0,0,0 radius=60"). ``tof_fwhm_ps`` > 0
    adds the column ``tof_dt`` (t2 - t1, ms) of a time-of-flight camera of that timing
    resolution, as ``peptflow simulate --tof-fwhm-ps``. Same seed, same rows."""
    if isinstance(tracers, str):
        tracers = [tracers]
    tracers = list(tracers)
    for spec in tracers:
        if not isinstance(spec, str):
            raise TypeError(f"tracers: expected tracer specs as text (\"circle ...\"), got "
                            f"{type(spec).__name__} {spec!r}")
    if duration_ms is not None:
        duration_ms = _interop.real(duration_ms, "duration_ms", positive=True)
    if max_lors is not None:
        max_lors = _interop.count(max_lors, "max_lors", 1)
    seed = _interop.count(seed, "seed")
    lor_rate_per_s = _interop.real(lor_rate_per_s, "lor_rate_per_s", positive=True)
    scatter_fraction = _interop.real(scatter_fraction, "scatter_fraction")
    random_fraction = _interop.real(random_fraction, "random_fraction")
    threads = _interop.count(threads, "threads", 1)
    if not isinstance(camera, str):
        raise TypeError(f"camera: expected \"faces\" or \"ring\", got {camera!r}")
    tof_fwhm_ps = _interop.real(tof_fwhm_ps, "tof_fwhm_ps")
    kwargs = {"camera": camera, "tof_fwhm_ps": tof_fwhm_ps}
    if blur_fwhm_mm is not None:
        kwargs["blur_fwhm_mm"] = _interop.real(blur_fwhm_mm, "blur_fwhm_mm")
    return _table(_core.simulate(tracers, duration_ms, max_lors, seed, lor_rate_per_s,
                                 scatter_fraction=scatter_fraction,
                                 random_fraction=random_fraction, threads=threads, **kwargs),
                  "lors")


def write_vtp(trajectories, path: PathLike) -> None:
    """Writes trajectories (a locations Table, with ``tracer`` and ``vx, vy, vz`` when
    known) as VTK XML PolyData for ParaView: one polyline per tracer."""
    data, extras = _core_and_extras(trajectories, 6)
    _core.write_vtp(data, extras, _os.fspath(path))
