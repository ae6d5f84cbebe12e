"""Hostile arrays and arguments given to the module (issue 19, item 9): refused up front with
the error a file with the same rows gets, naming the argument, never silently dropped."""
import numpy as np
import pytest

import peptflow


@pytest.fixture(scope="module")
def lors():
    # A static tracer: 4000 LoRs, times increasing.
    return peptflow.simulate(["static position=300,250,300"], max_lors=4000, seed=3).data


@pytest.fixture(scope="module")
def locations(lors):
    return peptflow.reconstruct(lors, sample_size=200).data


@pytest.mark.parametrize("value, text", [(np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf")])
def test_a_non_finite_lor_is_refused_naming_row_and_column(lors, value, text):
    bad = lors.copy()
    bad[1234, 2] = value  # y1
    with pytest.raises(peptflow.InputError) as info:
        peptflow.reconstruct(bad)
    assert isinstance(info.value, ValueError)
    assert str(info.value).startswith(f"lors: row 1234 (0-based), column y1: value is {text}")
    with pytest.raises(peptflow.InputError, match="column y1"):
        peptflow.reconstruct(bad, method="robust")


def test_none_in_a_list_is_a_type_error(lors):
    rows = lors[:300].tolist()
    rows[7][3] = None
    with pytest.raises(TypeError, match="^lors: an array of Python objects"):
        peptflow.reconstruct(rows)
    # The same rows without the None are numbers and work (converted once).
    rows[7][3] = float(lors[7, 3])
    assert len(peptflow.reconstruct(rows, sample_size=100)) == 3


@pytest.mark.parametrize("dtype, text", [(bool, "bool array"), (object, "Python objects"),
                                         (complex, "dtype complex128"), ("U8", "dtype <U8")])
def test_arrays_that_are_not_real_numbers_are_type_errors(lors, dtype, text):
    bad = lors[:400].astype(dtype)
    with pytest.raises(TypeError, match=f"^lors: .*{text}"):
        peptflow.reconstruct(bad)
    with pytest.raises(TypeError, match=f"^lors: .*{text}"):
        peptflow._core.reconstruct(bad)  # the binding itself, without the Python layer
    with pytest.raises(TypeError, match=f"^Table data: .*{text}"):
        peptflow.Table(bad)


def test_bool_and_structured_location_arrays_are_type_errors(locations):
    with pytest.raises(TypeError, match="^locations: a bool array"):
        peptflow.track(locations.astype(bool))
    structured = np.zeros(len(locations), dtype=[("t", "f8"), ("x", "f8")])
    with pytest.raises(TypeError, match="^locations: dtype"):
        peptflow._core.track(structured, {})
    with pytest.raises(TypeError, match=r"^extras\['tracer'\]: a bool array"):
        peptflow._core.track(locations, {"tracer": np.ones(len(locations), dtype=bool)})


@pytest.mark.parametrize("shape_of, text", [
    (lambda a: a[0, 0], r"got a 0-d array \(a scalar\)"),
    (lambda a: a[0], r"got shape \(7,\)"),
    (lambda a: a[:, :6], r"got shape \(4000, 6\)"),
    (lambda a: a.reshape(4000, 7, 1), r"got shape \(4000, 7, 1\)"),
])
def test_wrong_shapes_are_value_errors_naming_the_shape(lors, shape_of, text):
    with pytest.raises(ValueError, match=f"^lors: expected .*{text}"):
        peptflow._core.reconstruct(np.asarray(shape_of(lors)))
    with pytest.raises(ValueError, match="^lors: expected"):
        peptflow.reconstruct(shape_of(lors))


def test_non_contiguous_and_other_dtypes_give_the_same_locations(lors):
    reference = peptflow.reconstruct(lors, sample_size=200).data
    fortran = np.asfortranarray(lors)
    strided = np.repeat(lors, 2, axis=0)[::2]
    as_float32 = lors.astype(np.float32)
    assert not fortran.flags.c_contiguous and not strided.flags.c_contiguous
    np.testing.assert_array_equal(peptflow.reconstruct(fortran, sample_size=200).data, reference)
    np.testing.assert_array_equal(peptflow.reconstruct(strided, sample_size=200).data, reference)
    # float32 rounds the coordinates (7 digits of 300 mm: 3e-5 mm): the locations move by
    # about that much, far below the ~1 mm precision of a 200-LoR sample.
    close = peptflow.reconstruct(as_float32, sample_size=200).data
    np.testing.assert_allclose(close[:, 1:4], reference[:, 1:4], atol=0.05)


def test_a_huge_broadcast_view_is_refused_before_copying():
    view = np.broadcast_to(np.array([0, 0, 250, 300, 600, 250, 300], dtype=float),
                           (10**13, 7))
    with pytest.raises(ValueError, match=r"^lors: converting this shape \(10000000000000, 7\) "
                                         r"float64 array .* needs 560 TB"):
        peptflow.reconstruct(view)


def test_times_running_backwards_are_refused(lors, locations, scratch):
    bad = lors.copy()
    bad[[100, 101]] = bad[[101, 100]]
    if bad[101, 0] == bad[100, 0]:
        bad[101, 0] -= 1.0
    with pytest.raises(peptflow.InputError, match=r"^lors: row 101 \(0-based\): time .* is "
                                                  r"before .* \(times must not decrease"):
        peptflow.reconstruct(bad)
    # Locations: per tracer when a tracer column is given (as the CSV reader does).
    two = np.concatenate([locations, locations])
    with pytest.raises(peptflow.InputError, match=f"^locations: row {len(locations)} "):
        peptflow.track(two)
    tracer = np.repeat([1.0, 2.0], len(locations))
    peptflow.write_csv(peptflow.Table(two, {"tracer": tracer}), scratch / "two.csv")
    assert len(peptflow.read_locations(scratch / "two.csv")) == len(two)


def test_a_nan_extra_or_a_short_extra_is_refused(locations, scratch):
    n = len(locations)
    vx = np.zeros(n)
    vx[5] = np.nan
    with pytest.raises(peptflow.InputError, match=r"^extras\['vx'\]: row 5 \(0-based\): "
                                                  r"value is nan"):
        peptflow.write_csv(peptflow.Table(locations, {"vx": vx}), scratch / "out.csv")
    with pytest.raises(ValueError, match=r"^Table extras\['vx'\]: expected"):
        peptflow.Table(locations, {"vx": np.zeros(n - 1)})
    with pytest.raises(ValueError, match=r"^extras\['vx'\]: expected a 1-D array"):
        peptflow._core.write_locations(locations, {"vx": np.zeros(n - 1)},
                                       str(scratch / "out.csv"), "standard")
    assert not (scratch / "out.csv").exists()


def test_nan_locations_are_refused_by_track_and_the_writers(locations, scratch):
    bad = locations.copy()
    bad[3, 4] = np.nan  # error
    with pytest.raises(peptflow.InputError, match=r"^locations: row 3 \(0-based\), column "
                                                  r"error: value is nan"):
        peptflow.track(bad)
    with pytest.raises(peptflow.InputError, match="column error"):
        peptflow.write_vtp(bad, scratch / "t.vtp")
    assert not (scratch / "t.vtp").exists()


@pytest.mark.parametrize("kwargs, error, text", [
    ({"max_lors": -1}, ValueError, "^max_lors: must be at least 1, got -1"),
    ({"max_lors": 1.5}, TypeError, "^max_lors: expected an integer"),
    ({"max_lors": True}, TypeError, "^max_lors: expected an integer"),
    ({"duration_ms": float("nan")}, ValueError, "^duration_ms: must be a finite number > 0"),
    ({"duration_ms": 10, "threads": -1}, ValueError, "^threads: must be at least 1"),
    ({"duration_ms": 10, "seed": None}, TypeError, "^seed: expected an integer"),
    ({"duration_ms": 10, "tracers": [None]}, TypeError, "^tracers: expected tracer specs"),
    ({"duration_ms": 10, "camera": "cube"}, peptflow.OptionError, "^option 'camera'"),
    ({"duration_ms": 10, "camera": 3}, TypeError, "^camera: expected"),
    ({"duration_ms": 10, "tof_fwhm_ps": -1}, peptflow.OptionError, "^option 'tof_fwhm_ps'"),
    ({"duration_ms": 10, "tof_fwhm_ps": float("nan")}, ValueError, "^tof_fwhm_ps: must be a fin"),
    ({"duration_ms": 10, "tof_fwhm_ps": "50"}, TypeError, "^tof_fwhm_ps: expected a number"),
])
def test_bad_simulate_arguments_are_refused_naming_them(kwargs, error, text):
    with pytest.raises(error, match=text):
        peptflow.simulate(**kwargs)


def test_a_simulation_beyond_memory_is_refused_up_front():
    # 10^12 ms at 20,000 LoRs/s: 2e13 LoRs, 1.3 PB; refused at once, not after filling memory.
    with pytest.raises(peptflow.OptionError, match=r"^option 'duration_ms': about 2e\+13 LoRs "
                                                   r"\(1\.28e\+06 GB in memory\)"):
        peptflow.simulate(duration_ms=1e12)
    with pytest.raises(peptflow.OptionError, match="^option 'max_lors': about 1e\\+15 LoRs"):
        peptflow.simulate(max_lors=10**15)
    # With time of flight each LoR carries tof_dt too: 72 bytes, not 64.
    with pytest.raises(peptflow.OptionError, match=r"^option 'duration_ms': about 2e\+13 LoRs "
                                                   r"\(1\.44e\+06 GB in memory\)"):
        peptflow.simulate(duration_ms=1e12, tof_fwhm_ps=200)


def test_a_tracer_spec_string_is_one_tracer():
    table = peptflow.simulate("static position=300,250,300", max_lors=100)
    assert len(table) == 100 and set(np.unique(table["origin"])) <= {-1.0, 0.0, 1.0}


@pytest.mark.parametrize("kwargs, error, text", [
    ({"expected_tracers": -1}, ValueError, "^expected_tracers: must be at least 0"),
    ({"velocity_window": 0}, ValueError, "^velocity_window: must be at least 1"),
    ({"max_gap_ms": float("nan")}, ValueError, "^max_gap_ms: must be a finite number > 0"),
    ({"max_speed_m_s": True}, TypeError, "^max_speed_m_s: expected a number"),
    ({"compute_velocity": "yes"}, TypeError, "^compute_velocity: expected True or False"),
])
def test_bad_track_arguments_are_refused_naming_them(locations, kwargs, error, text):
    with pytest.raises(error, match=text):
        peptflow.track(locations, **kwargs)


def test_keywords_the_method_ignores_give_a_warning(lors):
    with pytest.warns(UserWarning, match="^keyword 'tracers' is used by method multi only: "
                                         "method birmingham ignores it"):
        peptflow.reconstruct(lors, tracers=3)
    with pytest.warns(UserWarning, match="^keyword 'sample_size' counts LoRs per sample, but "
                                         "the samples are time windows"):
        peptflow.reconstruct(lors, time_window_ms=20, sample_size=100)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a keyword the method uses: no warning
        peptflow.reconstruct(lors, fopt=0.3)


def test_more_tracers_than_pept_resolves_are_refused(locations):
    with pytest.raises(peptflow.OptionError, match="^option 'expected_tracers': must be in "
                                                   "0..1000"):
        peptflow.track(locations, expected_tracers=5000)


def test_work_beyond_max_work_hours_is_refused_up_front(lors):
    # 4000 LoRs on one thread: about 1e-7 h of work; the limit 1e-9 h refuses it at once.
    with pytest.raises(peptflow.OptionError, match=r"^option 'max_work_hours': about 4e\+03 "
                                                   r"LoRs \(given\) with these options"):
        peptflow.reconstruct(lors, threads=1, max_work_hours=1e-9)
    assert len(peptflow.reconstruct(lors, threads=1, max_work_hours=0)) > 0  # 0: no limit
