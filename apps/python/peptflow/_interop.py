"""pept interop without needing pept: its objects in, tables it can take out.

pept keeps LoRs in ``pept.LineData`` (``.lines``: an (n, M) float array, ``.columns``: the
M names, first ``t, x1, y1, z1, x2, y2, z2``) and points in ``pept.PointData``
(``.points``, ``.columns``: ``t, x, y, z`` then e.g. ``error``, ``label``, ``vx, vy, vz``),
in ms and mm as peptflow. Every peptflow function that takes LoRs or locations accepts any
object with those two attributes; this module never imports pept to do so. The columns
map as pept's files do (docs/formats-pept.md): core columns by name in any order, ``error``
0 and ``n_used`` 0 (unknown) when absent, every other column carried as a named extra
(pept's ``label`` stays ``label``; peptflow's own tracer id is ``tracer``).

The way back: a :class:`peptflow.Table` has ``.columns`` and ``.lines`` / ``.points`` (every
column, in ``columns`` order), so it is itself shaped like pept's objects, and
``Table.to_pept()`` makes a real ``pept.LineData`` / ``pept.PointData`` when pept is
installed.
"""
from __future__ import annotations

from typing import Dict, Optional, Sequence, Tuple

import numpy as _np

LOR_COLUMNS = ("t", "x1", "y1", "z1", "x2", "y2", "z2")
LOCATION_COLUMNS = ("t", "x", "y", "z", "error", "n_used")
# Location columns pept may not have, and the value they take then (as peptflow's CSV
# reader does for pept's PointData files).
_LOCATION_DEFAULTS = {"error": 0.0, "n_used": 0.0}


def numbers(obj, what: str) -> _np.ndarray:
    """``obj`` as a float64 array (no copy when it already is one), refusing what holds no
    numbers as the library's bindings do: bool, object (a None inside), complex, text and
    structured arrays are a TypeError naming ``what``."""
    a = obj if isinstance(obj, _np.ndarray) else _np.asarray(obj)
    kind = a.dtype.kind
    if kind == "b":
        raise TypeError(f"{what}: a bool array holds no coordinates or times: give numbers "
                        "(float64)")
    if kind == "O":
        raise TypeError(f"{what}: an array of Python objects (dtype object: a None or something "
                        "that is not a number inside?): give numbers (float64)")
    if kind not in "fiu":
        raise TypeError(f"{what}: dtype {a.dtype} is not real numbers: give float64")
    return _np.asarray(a, dtype=_np.float64)


def count(value, name: str, minimum: int = 0) -> int:
    """An integer argument (a Python or numpy integer, not a bool) of at least ``minimum``:
    TypeError / ValueError naming ``name`` otherwise."""
    if isinstance(value, (bool, _np.bool_)) or not isinstance(value, (int, _np.integer)):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__} {value!r}")
    if value < minimum:
        raise ValueError(f"{name}: must be at least {minimum}, got {value}")
    return int(value)


def real(value, name: str, positive: bool = False) -> float:
    """A finite real argument (not a bool; > 0 when ``positive``): TypeError / ValueError
    naming ``name`` otherwise."""
    if isinstance(value, (bool, _np.bool_)) or not isinstance(value, (int, float, _np.integer,
                                                                     _np.floating)):
        raise TypeError(f"{name}: expected a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not _np.isfinite(value) or (positive and value <= 0):
        raise ValueError(f"{name}: must be a finite number{' > 0' if positive else ''}, "
                         f"got {value}")
    return value


def pept_kind(obj) -> Optional[str]:
    """"lors" for an object shaped like pept.LineData, "locations" for one shaped like
    pept.PointData (an array attribute ``lines`` / ``points`` and ``columns``), else None."""
    if not hasattr(obj, "columns"):
        return None
    if hasattr(obj, "lines"):
        return "lors"
    if hasattr(obj, "points"):
        return "locations"
    return None


def _named_array(obj, kind: str) -> Tuple[_np.ndarray, list]:
    name = "lines" if kind == "lors" else "points"
    what = f"{type(obj).__name__}.{name}"
    data = numbers(getattr(obj, name), what)
    columns = [str(c) for c in obj.columns]
    if data.ndim != 2:
        raise ValueError(f"{what}: expected a 2-D array, got shape {data.shape}")
    if len(columns) != data.shape[1]:
        raise ValueError(f"{what}: {data.shape[1]} columns but {len(columns)} names in "
                         f".columns ({columns})")
    if len(set(columns)) != len(columns):
        raise ValueError(f"{what}: repeated column names in .columns ({columns})")
    return data, columns


def split_pept(obj) -> Tuple[_np.ndarray, Dict[str, _np.ndarray], str]:
    """(core (n, 7) or (n, 6) C-contiguous float64 array, {extra name: (n,) array}, kind) of
    an object shaped like pept.LineData / PointData. The core block is the object's own
    array when it already is exactly that (no copy), else one copy of the core columns."""
    kind = pept_kind(obj)
    if kind is None:
        raise TypeError(f"{type(obj).__name__}: expected an object with .lines or .points and "
                        ".columns (pept.LineData / pept.PointData)")
    data, columns = _named_array(obj, kind)
    core_names = LOR_COLUMNS if kind == "lors" else LOCATION_COLUMNS
    index = {c: i for i, c in enumerate(columns)}
    n = data.shape[0]
    if tuple(columns) == core_names and data.flags.c_contiguous:
        return data, {}, kind
    core = _np.empty((n, len(core_names)), dtype=_np.float64)
    for j, c in enumerate(core_names):
        if c in index:
            core[:, j] = data[:, index[c]]
        elif kind == "locations" and c in _LOCATION_DEFAULTS:
            core[:, j] = _LOCATION_DEFAULTS[c]
        else:
            raise ValueError(f"{type(obj).__name__}.columns: no column '{c}' (it has {columns}; "
                             f"peptflow needs {list(core_names[:4 if kind == 'locations' else 7])})")
    extras = {c: _np.ascontiguousarray(data[:, i]) for c, i in index.items()
              if c not in core_names}
    return core, extras, kind


def joined(data: _np.ndarray, extras: Dict[str, _np.ndarray], columns: Sequence[str]) -> _np.ndarray:
    """Every column of a table as one (n, len(columns)) float64 array, in ``columns`` order:
    the layout of pept's ``.lines`` / ``.points``. The core block alone is returned as is."""
    if not extras:
        return data
    out = _np.empty((len(data), len(columns)), dtype=_np.float64)
    out[:, :data.shape[1]] = data
    for j, name in enumerate(columns[data.shape[1]:], start=data.shape[1]):
        out[:, j] = extras[name]
    return out


def to_pept(kind: str, array: _np.ndarray, columns: Sequence[str], **kwargs):
    """A pept.LineData (LoRs) or pept.PointData (locations) of the array and its column
    names; extra keyword arguments (e.g. ``sample_size``) go to pept's constructor."""
    try:
        import pept
    except ImportError as e:
        raise ImportError("to_pept() needs pept (pip install pept); without it, a Table's "
                          ".lines / .points and .columns hold the same data") from e
    cls = pept.LineData if kind == "lors" else pept.PointData
    return cls(array, columns=list(columns), **kwargs)
