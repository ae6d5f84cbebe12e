"""The peptflow Python module: readers, reconstruct, track, bin, power, simulate, errors."""
import json
import math
import subprocess

import numpy as np
import pytest

import peptflow

# The standard static scene: blur sigma 4 mm per endpoint coordinate, 200 LoRs per sample,
# f_opt = 0.5 -> about 4 / sqrt(100) = 0.4 mm per axis and sample (docs/reconstruction.md), worse along
# the camera's z (normal to the faces). The mean of ~100 samples is then good to ~0.1 mm.
STATIC = (300.0, 250.0, 300.0)


@pytest.fixture(scope="module")
def static_lors():
    return peptflow.simulate([f"static position={STATIC[0]},{STATIC[1]},{STATIC[2]}"],
                             max_lors=20000, seed=7, scatter_fraction=0.0, random_fraction=0.0)


def test_simulate_is_deterministic_and_labelled(static_lors):
    again = peptflow.simulate(["static position=300,250,300"], max_lors=20000, seed=7,
                              scatter_fraction=0.0, random_fraction=0.0)
    assert static_lors.data.shape == (20000, 7)
    assert np.array_equal(static_lors.data, again.data)
    assert np.all(static_lors["origin"] == 1.0)  # no scatter, no randoms: all true LoRs
    assert np.all(np.diff(static_lors["t"]) >= 0)


def test_arrays_come_out_without_copies(static_lors):
    # The library's buffer is handed over: numpy does not own it, a capsule does.
    assert not static_lors.data.flags.owndata
    assert static_lors.data.flags.c_contiguous
    assert type(static_lors.data.base).__name__ == "PyCapsule"
    assert type(static_lors.extras["origin"].base).__name__ == "PyCapsule"


def test_reconstruct_static_point(static_lors):
    loc = peptflow.reconstruct(static_lors)
    assert loc.columns[:6] == list(peptflow.LOCATION_COLUMNS)
    assert len(loc) == 100  # 20000 / 200 complete samples
    assert np.all(loc["n_used"] == 100)  # floor(0.5 * 200)
    mean = loc.data[:, 1:4].mean(axis=0)
    assert abs(mean[0] - STATIC[0]) < 0.3 and abs(mean[1] - STATIC[1]) < 0.3
    assert abs(mean[2] - STATIC[2]) < 1.0
    spread = loc.data[:, 1:3].std(axis=0)
    assert np.all(spread < 1.0)  # ~0.4 mm expected per transverse axis


def test_reconstruct_reads_views_and_copies_alike(static_lors):
    contiguous = peptflow.reconstruct(static_lors.data)
    fortran = peptflow.reconstruct(np.asfortranarray(static_lors.data))  # converted once
    as_float32 = peptflow.reconstruct(static_lors.data.astype(np.float32).astype(np.float64))
    assert np.array_equal(contiguous.data, fortran.data)
    assert len(as_float32) == len(contiguous)


def test_reconstruct_matches_the_cli(static_lors, cli, scratch):
    """The module and the CLI run the same library: identical locations."""
    src = scratch / "lors.csv"
    out = scratch / "loc.csv"
    peptflow.write_csv(static_lors, src)
    subprocess.run([cli, "reconstruct", str(src), "-o", str(out), "--method", "robust"],
                   check=True, capture_output=True)
    from_cli = peptflow.read_locations(out)
    from_python = peptflow.reconstruct(static_lors, method="robust")
    assert np.array_equal(from_cli.data, from_python.data)


def test_multi_finds_two_static_tracers():
    lors = peptflow.simulate(["static position=250,250,300", "static position=350,250,300"],
                             max_lors=20000, seed=3)
    loc = peptflow.reconstruct(lors, method="multi", tracers=2)
    assert "cluster" in loc.extras
    x = loc["x"]
    near_a = np.abs(x - 250) < 3
    near_b = np.abs(x - 350) < 3
    assert near_a.sum() > 0.8 * 100 and near_b.sum() > 0.8 * 100
    assert abs(np.median(x[near_a]) - 250) < 0.5 and abs(np.median(x[near_b]) - 350) < 0.5


def test_track_gives_the_circle_speed():
    # 60 mm radius at 1 rev/s: |v| = 2 pi 60 mm/s = 0.377 m/s (= mm/ms).
    lors = peptflow.simulate(["circle centre=300,250,300 radius=60 rev_per_s=1"],
                             duration_ms=5000, seed=11)
    loc = peptflow.reconstruct(lors)
    tracks = peptflow.track(loc, expected_tracers=1)
    for c in ("tracer", "vx", "vy", "vz"):
        assert c in tracks.extras
    speed = np.sqrt(tracks["vx"] ** 2 + tracks["vy"] ** 2 + tracks["vz"] ** 2)
    expected = 2 * math.pi * 60 / 1000
    assert abs(np.median(speed) - expected) < 0.05 * expected


def test_read_birmingham_sample(data_dir):
    lors = peptflow.read_lors(data_dir / "birmingham" / "sample_2p_static.csv")
    assert lors.data.shape == (30026, 7)  # data-samples/README.md: 30,026 complete LoRs
    info = peptflow.probe(data_dir / "birmingham" / "sample_2p_static.csv")
    assert info["format"] == "birmingham" and info["kind"] == "lors"


def test_errors_are_typed_and_say_what_the_cli_says(scratch, cli):
    bad = scratch / "bad.csv"
    bad.write_text("t,x1,y1,z1,x2,y2,z2\n0,1,2,3,4,5,6\n1,1,2,oops,4,5,6\n")
    with pytest.raises(peptflow.InputError) as info:
        peptflow.read_lors(bad)
    assert isinstance(info.value, ValueError) and isinstance(info.value, peptflow.Error)
    assert str(info.value) == f"{bad}:3: column z1: 'oops' is not a number"
    run = subprocess.run([cli, "convert", str(bad), "-o", str(scratch / "out.csv")],
                         capture_output=True, text=True)
    assert run.returncode == 1
    assert run.stderr.strip() == f"peptflow: error: {info.value}"

    with pytest.raises(peptflow.IoError) as io_info:
        peptflow.read_lors(scratch / "missing.csv")
    assert isinstance(io_info.value, OSError)
    assert "missing.csv" in str(io_info.value)

    with pytest.raises(peptflow.OptionError, match="sample_size"):
        peptflow.reconstruct(np.zeros((10, 7)), sample_size=1)
    with pytest.raises(peptflow.OptionError, match="method"):
        peptflow.reconstruct(np.zeros((10, 7)), method="nonsense")
    with pytest.raises(ValueError):
        peptflow.reconstruct(np.zeros((10, 6)))


def test_power_summary(data_dir, scratch):
    truth = json.loads((data_dir / "mill" / "truth.json").read_text())
    report = scratch / "report"
    s = peptflow.power(data_dir / "mill" / "experiment.ini", report_dir=report)
    lever = s["estimators"]["lever_arm"]
    assert lever["computed"] and lever["agrees"]
    assert abs(lever["power_W"] - truth["lever_arm_power_W"]) < 4 * lever["stderr_W"]
    for name in ("summary.json", "report.html", "estimators.csv", "cells.csv"):
        assert (report / name).is_file()
    assert json.loads((report / "summary.json").read_text()) == s


def test_bin_occupancy_adds_up(data_dir):
    fields = peptflow.bin(data_dir / "mill" / "experiment.ini")
    assert set(fields) == {"3mm", "6mm"}
    for name, f in fields.items():
        assert len(f["f"]) == 15 * 36  # [grid] nr x ntheta
        # f_i = W_i / W_total: the cells hold everything not outside the mill.
        assert abs(f["f"].sum() - (1.0 - f["fraction_outside"])) < 1e-9
        assert f["has_velocity"] and f["tracers"] == 3


def test_ctypes_calls_the_c_library(c_library, static_lors):
    import ctypes

    lib = ctypes.CDLL(c_library)
    lib.pf_version.restype = ctypes.c_char_p
    assert lib.pf_version().decode() == peptflow.__version__
    lib.pf_context_new.restype = ctypes.c_void_p
    lib.pf_context_free.argtypes = [ctypes.c_void_p]
    lib.pf_reconstruct.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_double),
                                   ctypes.c_size_t, ctypes.c_void_p,
                                   ctypes.POINTER(ctypes.c_void_p)]
    lib.pf_locations_rows.argtypes = [ctypes.c_void_p]
    lib.pf_locations_rows.restype = ctypes.c_size_t
    lib.pf_locations_columns.argtypes = [ctypes.c_void_p]
    lib.pf_locations_columns.restype = ctypes.c_size_t
    lib.pf_locations_data.argtypes = [ctypes.c_void_p]
    lib.pf_locations_data.restype = ctypes.POINTER(ctypes.c_double)
    lib.pf_locations_free.argtypes = [ctypes.c_void_p]
    ctx = lib.pf_context_new()
    out = ctypes.c_void_p()
    lors = np.ascontiguousarray(static_lors.data)
    status = lib.pf_reconstruct(ctx, lors.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                                len(lors), None, ctypes.byref(out))
    assert status == 0
    rows, cols = lib.pf_locations_rows(out), lib.pf_locations_columns(out)
    got = np.ctypeslib.as_array(lib.pf_locations_data(out), shape=(rows, cols)).copy()
    lib.pf_locations_free(out)
    lib.pf_context_free(ctx)
    assert np.array_equal(got, peptflow.reconstruct(static_lors).data)


def gil_free_samples(call):
    """Runs call() in a thread; returns (seconds of the call, the share of the call's
    milliseconds in which this thread took a sample). With the GIL held through the call,
    this thread cannot run inside it: a share near 0; released, this thread runs whenever
    the OS gives it a core."""
    import threading
    import time

    go = threading.Event()
    span = {}

    def work():
        go.wait()
        span["t0"] = time.perf_counter()
        call()
        span["t1"] = time.perf_counter()

    worker = threading.Thread(target=work)
    worker.start()
    stamps, last = [], 0.0
    go.set()
    while worker.is_alive():
        now = time.perf_counter()
        if now - last > 1e-3:
            stamps.append(now)
            last = now
    worker.join()
    t0, t1 = span["t0"], span["t1"]
    inside = sum(1 for s in stamps if t0 + 0.01 < s < t1 - 0.01)
    return t1 - t0, inside / max(1.0, (t1 - t0 - 0.02) * 1e3)


def test_reconstruct_releases_the_gil():
    """Python keeps running while a reconstruction runs in another thread."""
    import re

    # 6e6 LoRs: about 0.25 s of robust reconstruction on one idle core (the 0.1 s floor
    # below leaves room for a faster kernel).
    lors = peptflow.simulate(["static position=300,250,300"], max_lors=6_000_000, seed=9)
    data = np.ascontiguousarray(lors.data)
    seconds, inside = gil_free_samples(lambda: peptflow.reconstruct(data, method="robust",
                                                                    threads=1))
    assert seconds > 0.1
    assert inside > 0.05  # idle machine: ~1; two cores loaded 4x over: ~0.25
    # The check can fail: a regex that backtracks holds the GIL for its whole run.
    backtracking = re.compile(r"(a+)+b")  # compiled first: the call is then C throughout
    text = "a" * 23
    seconds, inside = gil_free_samples(lambda: backtracking.match(text))
    assert seconds > 0.1 and inside < 0.02


def test_reconstruct_keywords_are_the_option_table(static_lors, cli, scratch):
    """Every option of `peptflow reconstruct` is a keyword of the same name; values are
    checked as the CLI checks them, and the error names the keyword."""
    names = [o["name"] for o in peptflow.reconstruct_options()]
    assert {"method", "sample_size", "overlap", "time_window_ms", "fopt", "threads",
            "tracers", "robust_sigma_mm", "cell_mm", "split_levels"} <= set(names)
    defaults = {o["name"]: o["default"] for o in peptflow.reconstruct_options()}
    assert defaults["sample_size"] == "200" and defaults["fopt"] == "0.5"
    # An option that had no keyword before the table: the same rows as the CLI's flag.
    src = scratch / "lors_kw.csv"
    out = scratch / "loc_kw.csv"
    peptflow.write_csv(static_lors, src)
    subprocess.run([cli, "reconstruct", str(src), "-o", str(out), "--drop-factor", "2",
                    "--sample-size", "150"], check=True, capture_output=True)
    from_cli = peptflow.read_locations(out)
    from_python = peptflow.reconstruct(static_lors, drop_factor=2.0, sample_size=150)
    assert np.array_equal(from_cli.data, from_python.data)
    assert len(from_python) == 20000 // 150
    # Lists, booleans and numpy numbers convert; None keeps the default.
    peptflow.reconstruct(static_lors, method="multi", split_levels=[0.2, 0.5], prefetch=False,
                         sample_size=np.int64(200), tracers=None)
    for kwargs, message in [({"fopt": 2.0}, "option 'fopt': must be in (0, 1], got '2.0'"),
                            ({"sample_size": -3}, "option 'sample_size': expected a whole"),
                            ({"time_window_ms": math.nan}, "option 'time_window_ms'"),
                            ({"colour": 1}, "option 'colour': unknown option"),
                            ({"sample_size": 100, "overlap": 100}, "option 'overlap'")]:
        with pytest.raises(peptflow.OptionError, match=message.replace("(", r"\(")
                           .replace(")", r"\)").replace("[", r"\[")):
            peptflow.reconstruct(static_lors, **kwargs)


def test_time_of_flight_and_the_ring_camera_in_memory():
    # A ToF camera of 50 ps FWHM places each line's point within c * 21 ps / 2 = 3.2 mm (sigma)
    # along it: for the two-face camera that is mostly z, where the 4 mm blur gives ~0.64 mm a
    # sample. The Table's own column tof_dt is used; 0.62 of the z error was seen (200 samples,
    # ~5 % sampling error): it must be below 0.8. tof_fwhm_ps = 0 ignores the times.
    lors = peptflow.simulate(["static position=300,250,300"], max_lors=40000, seed=5,
                             scatter_fraction=0.0, random_fraction=0.0, tof_fwhm_ps=50)
    assert lors.columns[-2:] == ["origin", "tof_dt"]
    assert np.all(np.isfinite(lors["tof_dt"]))
    plain = peptflow.reconstruct(lors.data)
    timed = peptflow.reconstruct(lors, tof_fwhm_ps=50)
    explicit = peptflow.reconstruct(lors.data, tof_dt=lors["tof_dt"], tof_fwhm_ps=50)
    assert np.array_equal(timed.data, explicit.data)
    assert np.array_equal(peptflow.reconstruct(lors, tof_fwhm_ps=0).data, plain.data)

    def rms_z(t):
        return math.sqrt(np.mean((t["z"] - 300.0) ** 2))

    assert rms_z(timed) < 0.8 * rms_z(plain)
    with pytest.raises(peptflow.OptionError, match="tof_fwhm_ps.*no time of flight"):
        peptflow.reconstruct(lors.data, tof_fwhm_ps=50)
    with pytest.raises(ValueError, match="tof_dt"):
        peptflow.reconstruct(lors.data, tof_dt=lors["tof_dt"][:10], tof_fwhm_ps=50)
    # The ECAT HR++ ring, centred on its axis: a static tracer at its centre is found within
    # about 0.9 mm (3-D RMS of one 200-LoR sample, docs/simulator.md); 100 samples here.
    ring = peptflow.simulate(["static position=0,0,0"], max_lors=20000, seed=5, camera="ring")
    loc = peptflow.reconstruct(ring)
    assert len(loc) == 100
    assert math.sqrt(np.mean(np.sum(loc.data[:, 1:4] ** 2, axis=1))) < 1.2
