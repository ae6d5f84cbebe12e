// The arrays the bindings take, checked up front as the file readers check a file: real
// numbers only (bool, object, complex, text and structured arrays are a TypeError naming the
// argument), the shape (n, N) (anything else, a 0-d array included, a ValueError), no copy
// larger than the machine's memory (a broadcast view of 10^13 rows), every value finite and
// times that never decrease (per tracer when a `tracer` column is given): a peptflow.InputError
// "ARG: row I (0-based), column C: ...", the message a file would get.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <string>

#include "peptflow/core/batch.hpp"

namespace peptflow::python {

namespace py = pybind11;

/// The bytes of physical memory of this machine (0 when unknown).
std::size_t physical_memory_bytes();

/// `obj` (an array or anything numpy.asarray takes) as a C-contiguous float64 (n, N) array,
/// the same object when it already is one; checked as described above. `names` are the N
/// column names (for messages); `what` names the argument.
py::array_t<double, py::array::c_style> checked_rows(const py::handle& obj, std::size_t columns,
                                                     const char* const* names,
                                                     const std::string& what);

/// An extra column: a real-number 1-D array of `n` finite values, as C-contiguous float64.
py::array_t<double, py::array::c_style> checked_column(const py::handle& obj, std::size_t n,
                                                       const std::string& what);

/// Every value of n rows of `columns` finite, times (column 0) non-decreasing; with `tracer`
/// (n values, may be null) the times of each tracer id separately. Throws InputError.
void check_rows(const double* rows, std::size_t n, std::size_t columns, const char* const* names,
                const double* tracer, const std::string& what);

/// A LorView of a checked (n, 7) array (read in place).
LorView lor_view(const py::array_t<double, py::array::c_style>& rows);

/// A LocationBatch (a copy: track and the writers need an owning batch) from core rows and
/// extras, every part checked as above ("locations", "extras['NAME']").
LocationBatch location_batch(const py::handle& core, const py::dict& extras);

}  // namespace peptflow::python
