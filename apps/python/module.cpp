// peptflow._core: the pybind11 binding of the library (the Python layer is peptflow/__init__.py).
//
// Arrays in: a C-contiguous float64 (n, 7) LoR array is read in place (a LorView, no copy);
// anything else is converted once by numpy.ascontiguousarray. Arrays out: the batch's
// std::vector storage is moved onto the heap and owned by a capsule that is the numpy
// array's base, so results are never copied. Long calls release the GIL. Library errors
// become peptflow.InputError / IoError / OptionError (subclasses of peptflow.Error and of
// ValueError / OSError) with the library's message, which is what the CLI prints.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "arrays.hpp"
#include "peptflow/config/experiment.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/options.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/reconstruct/reconstruct.hpp"
#include "peptflow/report/cells.hpp"
#include "peptflow/report/html.hpp"
#include "peptflow/report/vtk.hpp"
#include "peptflow/sim/simulator.hpp"
#include "peptflow/sim/tof.hpp"
#include "peptflow/track/track.hpp"

namespace py = pybind11;
using namespace peptflow;

namespace {

/// A 1-D or 2-D float64 array owning `values` (moved, never copied) through a capsule.
py::array_t<double> adopt(std::vector<double>&& values, std::size_t rows, std::size_t cols) {
  auto* heap = new std::vector<double>(std::move(values));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  if (cols == 0)
    return py::array_t<double>({static_cast<py::ssize_t>(rows)}, {sizeof(double)}, heap->data(),
                               owner);
  return py::array_t<double>(
      {static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)},
      {static_cast<py::ssize_t>(cols * sizeof(double)), static_cast<py::ssize_t>(sizeof(double))},
      heap->data(), owner);
}

/// (core (n, N) array, {extra name: (n,) array}) from a batch, moving its storage.
template <std::size_t N>
py::tuple to_python(RowBatch<N>&& batch) {
  const std::size_t rows = batch.size();
  py::dict extras;
  for (auto& e : batch.extras()) extras[py::str(e.name)] = adopt(std::move(e.values), rows, 0);
  py::array_t<double> core = adopt(std::move(batch.storage()), rows, N);
  return py::make_tuple(core, extras);
}

constexpr const char* kLorNames[] = {"t", "x1", "y1", "z1", "x2", "y2", "z2"};

/// Checked LoR rows (arrays.hpp): refused up front as a file with the same rows would be.
py::array_t<double, py::array::c_style> lor_rows(const py::handle& lors) {
  auto rows = python::checked_rows(lors, 7, kLorNames, "lors");
  {
    py::gil_scoped_release nogil;
    python::check_rows(rows.data(), static_cast<std::size_t>(rows.shape(0)), 7, kLorNames, nullptr,
                       "lors");
  }
  return rows;
}

io::ReadOptions read_options(const std::string& format) {
  io::ReadOptions o;
  o.format = io::format_from_string(format, "format");
  return o;
}

/// A class's cell table (report::cell_table: the columns of cells.csv) as arrays.
py::dict fields_dict(const report::NamedGrid& ng) {
  report::CellTable t = report::cell_table(ng);
  const std::size_t n = ng.grid->cell_count();
  py::dict d;
  for (auto& c : t.columns) d[py::str(c.name)] = adopt(std::move(c.values), n, 0);
  d["has_velocity"] = ng.grid->has_velocity();
  d["observed_s"] = ng.grid->observed_time_s();
  d["fraction_outside"] = ng.grid->fraction_outside();
  return d;
}

/// A keyword's value as the text an option table parses: bool as true/false, a list or
/// tuple as comma-separated items, a number as Python's repr (which round-trips).
std::string option_text(const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string s;
    for (const auto& item : v) {
      if (!s.empty()) s += ',';
      s += option_text(item);
    }
    return s;
  }
  return py::str(v).cast<std::string>();
}

/// Options of type T from keyword arguments named as the entries of `table` (strict
/// values, the entries' checks, then validate()); OptionError names the keyword.
template <class T>
T options_from_kwargs(const options::Table<T>& table, const py::dict& kwargs) {
  T o;
  for (const auto& item : kwargs) {
    if (item.second.is_none()) continue;  // None: the default
    table.set(o, item.first.cast<std::string>(), option_text(item.second));
  }
  o.validate();
  return o;
}

/// The entries of `table` as a list of dicts (name, type, default, unit, help).
template <class T>
py::list option_rows(const options::Table<T>& table) {
  py::list rows;
  const T defaults;
  for (const auto& e : table.entries()) {
    py::dict d;
    d["name"] = e.name;
    d["type"] = std::string(options::to_string(e.type));
    d["default"] = e.get(defaults);
    d["unit"] = e.unit;
    d["help"] = e.help;
    rows.append(d);
  }
  return rows;
}

/// Refuses, before any work, a simulation whose LoRs (all kept in memory here: 7 values and
/// `origin`, and `tof_dt` if `timed`) would need more than half of this machine's memory.
void refuse_oversized_simulation(const sim::SimulationOptions& o, bool timed) {
  const double by_time = o.duration_ms ? o.camera.lor_rate_per_s * *o.duration_ms / 1000.0
                                       : std::numeric_limits<double>::infinity();
  const double lors = o.max_lors ? std::min(by_time, static_cast<double>(*o.max_lors)) : by_time;
  const double bytes = lors * (timed ? 9.0 : 8.0) * sizeof(double);
  const double memory = static_cast<double>(python::physical_memory_bytes());
  if (memory <= 0 || bytes <= memory / 2) return;
  const char* option =
      o.max_lors && static_cast<double>(*o.max_lors) <= by_time ? "max_lors" : "duration_ms";
  char what[320];
  std::snprintf(what, sizeof what,
                "about %.3g LoRs (%.3g GB in memory) is more than half of this machine's "
                "%.3g GB: give a smaller max_lors or duration_ms, or stream them to a file "
                "with `peptflow simulate -o FILE`",
                lors, bytes / 1e9, memory / 1e9);
  throw OptionError(option, what);
}

/// peptflow.Error and its subclasses, and the translator of the C++ errors.
void bind_errors(py::module_& m) {
  // Exceptions: peptflow.Error and its subclasses, created here so the C++ translator can
  // raise them; bases make `except ValueError` / `except OSError` work too.
  static py::handle error = PyErr_NewException("peptflow.Error", PyExc_Exception, nullptr);
  static py::handle input_error = PyErr_NewException(
      "peptflow.InputError", py::make_tuple(error, py::handle(PyExc_ValueError)).release().ptr(),
      nullptr);
  static py::handle option_error = PyErr_NewException(
      "peptflow.OptionError", py::make_tuple(error, py::handle(PyExc_ValueError)).release().ptr(),
      nullptr);
  static py::handle io_error =
      PyErr_NewException("peptflow.IoError",
                         py::make_tuple(error, py::handle(PyExc_OSError)).release().ptr(), nullptr);
  m.attr("Error") = error;
  m.attr("InputError") = input_error;
  m.attr("OptionError") = option_error;
  m.attr("IoError") = io_error;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const IoError& e) {
      PyErr_SetString(io_error.ptr(), e.what());
    } catch (const OptionError& e) {
      PyErr_SetString(option_error.ptr(), e.what());
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
}

/// formats, read_lors, read_locations, probe, write_lors, write_locations.
void bind_io(py::module_& m) {
  m.def(
      "formats",
      [] {
        py::list out;
        for (const auto& f : io::formats())
          out.append(py::make_tuple(std::string(f.name), std::string(f.summary)));
        return out;
      },
      "The names the format= arguments take, with what each reads: [(name, summary), ...].");
  m.def(
      "read_lors",
      [](const std::vector<std::filesystem::path>& paths, const std::string& format) {
        LorBatch b;
        {
          py::gil_scoped_release nogil;
          b = io::read_all_lors(paths, read_options(format));
        }
        return to_python(std::move(b));
      },
      py::arg("paths"), py::arg("format") = "auto",
      "Reads LoR files into ((n, 7) array, extras); format: a name of formats().");
  m.def(
      "read_locations",
      [](const std::vector<std::filesystem::path>& paths, const std::string& format) {
        LocationBatch b;
        {
          py::gil_scoped_release nogil;
          b = io::read_all_locations(paths, read_options(format));
        }
        return to_python(std::move(b));
      },
      py::arg("paths"), py::arg("format") = "auto",
      "Reads location files into ((n, 6) array, extras); format: a name of formats().");
  m.def(
      "probe",
      [](const std::filesystem::path& path) {
        const io::SourceInfo info = io::probe(path);
        py::dict d;
        d["format"] = std::string(io::to_string(info.format));
        d["kind"] = std::string(io::to_string(info.kind));
        d["columns"] = info.columns;
        d["separation_mm"] = info.separation_mm;
        d["declared_rows"] = info.declared_rows;
        d["attributes"] = info.attributes;
        return d;
      },
      py::arg("path"), "Format, kind and columns of a file without reading its rows.");

  m.def(
      "write_lors",
      [](const py::object& core, const std::filesystem::path& path, const std::string& dialect) {
        auto rows = lor_rows(core);
        LorBatch b;
        b.storage().assign(rows.data(), rows.data() + rows.shape(0) * 7);
        io::WriteOptions o;
        o.csv_dialect = io::csv_dialect_from_string(dialect, "dialect");
        py::gil_scoped_release nogil;
        auto w = io::create_lor_writer(path, o);
        w->write(b);
        w->commit();
      },
      py::arg("lors"), py::arg("path"), py::arg("dialect") = "standard");
  m.def(
      "write_locations",
      [](const py::object& core, const py::dict& extras, const std::filesystem::path& path,
         const std::string& dialect) {
        LocationBatch b = python::location_batch(core, extras);
        io::WriteOptions o;
        o.csv_dialect = io::csv_dialect_from_string(dialect, "dialect");
        py::gil_scoped_release nogil;
        auto w = io::create_location_writer(path, o);
        w->write(b);
        w->commit();
      },
      py::arg("locations"), py::arg("extras"), py::arg("path"), py::arg("dialect") = "standard");
}

/// reconstruct, reconstruct_options, track.
void bind_reconstruct_track(py::module_& m) {
  m.def(
      "reconstruct",
      [](const py::object& lors, const py::kwargs& kwargs) {
        auto rows = lor_rows(lors);
        const LorView view = python::lor_view(rows);
        // tof_dt: the LoRs' t2 - t1 (ms), one per row; every other keyword is an option.
        py::dict opts;
        py::object tof = py::none();
        for (const auto& item : kwargs) {
          if (item.first.cast<std::string>() == "tof_dt")
            tof = py::reinterpret_borrow<py::object>(item.second);
          else
            opts[item.first] = item.second;
        }
        const auto o = options_from_kwargs(reconstruct::reconstruct_option_table(), opts);
        py::array_t<double, py::array::c_style> tof_col;
        if (!tof.is_none()) tof_col = python::checked_column(tof, view.size(), "tof_dt");
        const std::span<const double> tof_dt(tof.is_none() ? nullptr : tof_col.data(),
                                             tof.is_none() ? 0 : view.size());
        // Keywords the method ignores: a warning naming each (the CLI prints a note).
        for (const auto& ignored : reconstruct::ignored_options(o)) {
          const std::string text = "keyword '" + ignored.name + "' " + ignored.reason;
          if (PyErr_WarnEx(PyExc_UserWarning, text.c_str(), 1) < 0) throw py::error_already_set();
        }
        LocationBatch out;
        {
          py::gil_scoped_release nogil;
          out = reconstruct::reconstruct(view, tof_dt, o);
        }
        return to_python(std::move(out));
      },
      py::arg("lors"),
      "Tracer locations from an (n, 7) LoR array (read in place when C-contiguous float64); "
      "keywords: the options of reconstruct_options() and tof_dt (t2 - t1 in ms per LoR, for "
      "tof_fwhm_ps > 0).");
  m.def(
      "reconstruct_options", [] { return option_rows(reconstruct::reconstruct_option_table()); },
      "The reconstruction options: name, type, default, unit and help of each.");

  m.def(
      "track",
      [](const py::object& core, const py::dict& extras, int expected_tracers, double max_gap_ms,
         double max_speed_m_s, std::optional<double> max_error_mm, int velocity_window,
         bool compute_velocity) {
        LocationBatch in = python::location_batch(core, extras);
        track::TrackOptions o;
        o.link.expected_tracers = expected_tracers;
        o.link.max_gap_ms = max_gap_ms;
        o.link.max_speed_mm_per_ms = max_speed_m_s;
        o.velocity.max_gap_ms = max_gap_ms;
        o.velocity.window = velocity_window;
        if (max_error_mm) o.filter.max_error_mm = *max_error_mm;
        o.compute_velocity = compute_velocity;
        track::TrackResult r;
        {
          py::gil_scoped_release nogil;
          o.validate();
          r = track::track(in, o);
        }
        return to_python(std::move(r.trajectories));
      },
      py::arg("locations"), py::arg("extras"), py::arg("expected_tracers") = 0,
      py::arg("max_gap_ms") = 50.0, py::arg("max_speed_m_s") = 5.0,
      py::arg("max_error_mm") = py::none(), py::arg("velocity_window") = 11,
      py::arg("compute_velocity") = true);
}

/// bin_config and power: an experiment file through the pipeline.
void bind_experiment(py::module_& m) {
  m.def(
      "bin_config",
      [](const std::filesystem::path& config_path) {
        std::vector<pipeline::ClassRun> runs;
        config::ExperimentConfig cfg;
        {
          py::gil_scoped_release nogil;
          cfg = config::load_experiment(config_path);
          pipeline::BinOptions bo;
          bo.blocks = cfg.blocks;
          runs = pipeline::bin_classes(cfg, bo);
        }
        py::dict out;
        for (const auto& run : runs) {
          py::dict d = fields_dict({run.name, &run.binned.total, run.mass_kg, 0.0, cfg.power.g});
          d["tracers"] = run.binned.tracers;
          out[py::str(run.name)] = d;
        }
        return out;
      },
      py::arg("config"), "Per size class of an experiment file: the Eulerian cell fields.");

  m.def(
      "power",
      [](const std::filesystem::path& config_path, std::optional<std::filesystem::path> report_dir,
         std::optional<std::filesystem::path> vtk_dir) {
        std::string json, html;
        {
          py::gil_scoped_release nogil;
          const auto cfg = config::load_experiment(config_path);
          const pipeline::ExperimentResult r = pipeline::run_experiment(cfg);
          if (report_dir) report::write_power_outputs(r, *report_dir);
          if (vtk_dir) {
            std::vector<report::NamedGrid> grids;
            for (const auto& c : r.classes)
              grids.push_back(
                  {c.name, &c.binned.total, c.mass_kg, r.omega_rad_s, r.config.power.g});
            grids.push_back(
                {"charge", &r.charge, r.charge_mass_kg, r.omega_rad_s, r.config.power.g});
            std::filesystem::create_directories(*vtk_dir);
            report::write_grids_vtu(grids, *vtk_dir / "grid.vtu");
          }
          json = report::summary_json(r);
          html = report::render_report(r);  // for PowerResult.figures (notebooks)
        }
        return py::make_tuple(json, html);
      },
      py::arg("config"), py::arg("report_dir") = py::none(), py::arg("vtk_dir") = py::none(),
      "Runs the power chain; returns (summary.json, report.html) as text (parsed in Python).");
}

/// simulate and write_vtp.
void bind_simulate_vtp(py::module_& m) {
  m.def(
      "simulate",
      [](const std::vector<std::string>& tracers, std::optional<double> duration_ms,
         std::optional<std::uint64_t> max_lors, std::uint64_t seed, double lor_rate_per_s,
         double blur_fwhm_mm, double scatter_fraction, double random_fraction, unsigned threads,
         const std::string& camera, double tof_fwhm_ps) {
        sim::Scene scene;
        for (const auto& spec : tracers)
          scene.tracers.push_back(sim::parse_tracer(spec, "tracers"));
        sim::SimulationOptions o;
        o.seed = seed, o.duration_ms = duration_ms, o.max_lors = max_lors, o.threads = threads;
        o.camera.geometry = sim::camera_geometry_from_string(camera.c_str(), "camera");
        sim::TofOptions tof;
        tof.fwhm_ps = tof_fwhm_ps, tof.seed = seed;  // as `peptflow simulate --tof-fwhm-ps`
        try {
          if (tof_fwhm_ps != 0.0) tof.validate();
        } catch (const OptionError& e) {
          throw OptionError("tof_fwhm_ps", e.reason());
        }
        o.camera.lor_rate_per_s = lor_rate_per_s;
        o.camera.blur_fwhm_mm = blur_fwhm_mm;
        o.camera.scatter_fraction = scatter_fraction;
        o.camera.random_fraction = random_fraction;
        if (!duration_ms && !max_lors)
          throw OptionError("duration_ms", "give duration_ms or max_lors (the stream is endless)");
        o.validate();
        refuse_oversized_simulation(o, tof_fwhm_ps > 0.0);
        LorBatch all, chunk;
        {
          py::gil_scoped_release nogil;
          sim::Simulator s(scene, o);
          while (s.next(chunk, 1 << 18)) {
            if (tof_fwhm_ps > 0.0) sim::add_time_of_flight(chunk, s.scene(), tof, all.size());
            all.append(chunk);
          }
        }
        return to_python(std::move(all));
      },
      py::arg("tracers"), py::arg("duration_ms") = py::none(), py::arg("max_lors") = py::none(),
      py::arg("seed") = 1, py::arg("lor_rate_per_s") = 20000.0,
      py::arg("blur_fwhm_mm") = sim::CameraOptions{}.blur_fwhm_mm,
      py::arg("scatter_fraction") = 0.1, py::arg("random_fraction") = 0.1, py::arg("threads") = 1,
      py::arg("camera") = "faces", py::arg("tof_fwhm_ps") = 0.0);

  m.def(
      "write_vtp",
      [](const py::object& core, const py::dict& extras, const std::filesystem::path& path) {
        LocationBatch b = python::location_batch(core, extras);
        py::gil_scoped_release nogil;
        report::write_trajectories_vtp(b, path);
      },
      py::arg("locations"), py::arg("extras"), py::arg("path"));
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "peptflow C++ core (use the `peptflow` package)";
  m.attr("__version__") = std::string(version());
  bind_errors(m);
  bind_io(m);
  bind_reconstruct_track(m);
  bind_experiment(m);
  bind_simulate_vtp(m);
}
