// Up-front checks of the arrays given to the bindings (arrays.hpp).
#include "arrays.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>

#include "peptflow/core/error.hpp"

namespace peptflow::python {

namespace {

std::string shape_text(const py::array& a) {
  if (a.ndim() == 0) return "a 0-d array (a scalar)";
  std::string s = "shape (";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(a.shape(i));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string bytes_text(double bytes) {
  const char* unit[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  int k = 0;
  while (bytes >= 1000.0 && k < 6) bytes /= 1000.0, ++k;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g %s", bytes, unit[k]);
  return buf;
}

/// `obj` as a numpy array of real numbers (TypeError naming `what` otherwise).
py::array real_array(const py::handle& obj, const std::string& what) {
  py::array a;
  if (py::isinstance<py::array>(obj)) {
    a = py::reinterpret_borrow<py::array>(obj);
  } else {
    try {
      a = py::module_::import("numpy").attr("asarray")(obj);
    } catch (py::error_already_set& e) {
      throw py::value_error(what + ": not an array of numbers (" + std::string(e.what()) + ")");
    }
  }
  const char kind = a.dtype().kind();
  if (kind == 'f' || kind == 'i' || kind == 'u') return a;
  const std::string dtype = py::str(a.dtype()).cast<std::string>();
  if (kind == 'b')
    throw py::type_error(what + ": a bool array holds no coordinates or times: give numbers " +
                         "(float64)");
  if (kind == 'O')
    throw py::type_error(what + ": an array of Python objects (dtype object: a None or " +
                         "something that is not a number inside?): give numbers (float64)");
  throw py::type_error(what + ": dtype " + dtype + " is not real numbers: give float64");
}

/// The array as C-contiguous float64, converting once, unless the copy would not fit.
py::array_t<double, py::array::c_style> as_float64(const py::array& a, const std::string& what) {
  using Out = py::array_t<double, py::array::c_style>;
  if (py::isinstance<Out>(a) && (a.flags() & py::array::c_style)) return a.cast<Out>();
  const double bytes = static_cast<double>(a.size()) * sizeof(double);
  const std::size_t memory = physical_memory_bytes();
  if (memory > 0 && bytes > static_cast<double>(memory))
    throw py::value_error(what + ": converting this " + shape_text(a) + " " +
                          py::str(a.dtype()).cast<std::string>() +
                          " array to C-contiguous float64 needs " + bytes_text(bytes) +
                          ", more than this machine's " + bytes_text(static_cast<double>(memory)) +
                          " of memory (a broadcast view?): give a real float64 array");
  return Out::ensure(a);
}

std::string value_text(double v) {
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

}  // namespace

std::size_t physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long size = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || size <= 0) return 0;
  return static_cast<std::size_t>(pages) * static_cast<std::size_t>(size);
}

py::array_t<double, py::array::c_style> checked_rows(const py::handle& obj, std::size_t columns,
                                                     const char* const* names,
                                                     const std::string& what) {
  const py::array a = real_array(obj, what);
  if (a.ndim() != 2 || a.shape(1) != static_cast<py::ssize_t>(columns)) {
    std::string want;
    for (std::size_t j = 0; j < columns; ++j) {
      if (j > 0) want.append(", ");
      want.append(names[j]);  // appends: GCC 12 warns falsely on "..." + string under LTO
    }
    throw py::value_error(what + ": expected an array of shape (n, " + std::to_string(columns) +
                          ") (columns " + want + "), got " + shape_text(a));
  }
  return as_float64(a, what);
}

py::array_t<double, py::array::c_style> checked_column(const py::handle& obj, std::size_t n,
                                                       const std::string& what) {
  const py::array a = real_array(obj, what);
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n)
    throw py::value_error(what + ": expected a 1-D array of " + std::to_string(n) +
                          " values (one per row), got " + shape_text(a));
  auto col = as_float64(a, what);
  const double* p = col.data();
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(p[i]))
      throw InputError::in_file(what, "row " + std::to_string(i) + " (0-based): value is " +
                                          value_text(p[i]) +
                                          " (peptflow takes finite numbers only, as in a file)");
  return col;
}

void check_rows(const double* rows, std::size_t n, std::size_t columns, const char* const* names,
                const double* tracer, const std::string& what) {
  for (std::size_t i = 0; i < n * columns; ++i)
    if (!std::isfinite(rows[i]))
      throw InputError::in_file(what, "row " + std::to_string(i / columns) + " (0-based), column " +
                                          names[i % columns] + ": value is " + value_text(rows[i]) +
                                          " (peptflow takes finite numbers only, as in a file)");
  constexpr double kStart = -std::numeric_limits<double>::infinity();
  double last = kStart;
  std::map<double, double> last_by_tracer;
  for (std::size_t i = 0; i < n; ++i) {
    double* previous = &last;
    if (tracer) previous = &last_by_tracer.try_emplace(tracer[i], kStart).first->second;
    const double t = rows[i * columns];
    if (t < *previous) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "row %zu (0-based): time %.17g ms is before %.17g ms%s", i, t,
                    *previous, tracer ? " (the previous row of the same tracer)" : "");
      throw InputError::in_file(what, std::string(buf) +
                                          " (times must not decrease, as in a file: sort the rows "
                                          "by time)");
    }
    *previous = t;
  }
}

LorView lor_view(const py::array_t<double, py::array::c_style>& rows) {
  return LorView(rows.data(), static_cast<std::size_t>(rows.shape(0)));
}

LocationBatch location_batch(const py::handle& core, const py::dict& extras) {
  static const char* const kNames[] = {"t", "x", "y", "z", "error", "n_used"};
  auto rows = checked_rows(core, 6, kNames, "locations");
  const std::size_t n = static_cast<std::size_t>(rows.shape(0));
  LocationBatch b;
  b.storage().assign(rows.data(), rows.data() + n * 6);
  const double* tracer = nullptr;
  for (auto item : extras) {
    const std::string name = py::str(item.first).cast<std::string>();
    auto col = checked_column(item.second, n, "extras['" + name + "']");
    const std::size_t k = b.add_extra(name);
    b.extras()[k].values.assign(col.data(), col.data() + n);
  }
  for (const auto& e : b.extras())
    if (e.name == "tracer") tracer = e.values.data();
  check_rows(b.storage().data(), n, 6, kNames, tracer, "locations");
  return b;
}

}  // namespace peptflow::python
