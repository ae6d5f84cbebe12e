// libFuzzer target: peptflow's HDF5 schema checks and readers on well-formed HDF5 files whose
// CONTENT the fuzzer chooses (structure-aware). The bytes decide the kind, the root and
// dataset attributes (schema, kind, columns, units, rows; fixed-length or variable-length
// strings, as h5py writes them), the dataset's type, rank and shape, and its values (NaN,
// Inf, times running backwards, ...). The file is written through the HDF5 API, so every
// input reaches peptflow's own code instead of stopping in libhdf5's parser (fuzz_hdf5
// mutates raw file bytes; see docs/robustness.md for why both exist).
#include <hdf5.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/hdf5.hpp"

namespace {

/// Reads the input front to back; past the end it yields zeros.
struct Bytes {
  const std::uint8_t* p;
  std::size_t n;
  std::uint8_t u8() { return n ? (--n, *p++) : 0; }
  std::string text(std::size_t max) {
    const std::size_t len = std::min<std::size_t>(u8() % (max + 1), n);
    std::string s(reinterpret_cast<const char*>(p), len);
    p += len, n -= len;
    return s;
  }
  double f64() {
    std::uint64_t v = 0;
    for (int k = 0; k < 8; ++k) v = (v << 8) | u8();
    double d;
    std::memcpy(&d, &v, 8);
    return d;
  }
};

void text_attribute(hid_t object, const char* name, const std::string& value, bool vlen) {
  hid_t type = H5Tcopy(H5T_C_S1);
  hid_t space = H5Screate(H5S_SCALAR);
  if (vlen) {
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    hid_t a = H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char* c = value.c_str();
    H5Awrite(a, type, &c);
    H5Aclose(a);
  } else {
    H5Tset_size(type, value.empty() ? 1 : value.size());
    hid_t a = H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, type, value.empty() ? "" : value.c_str());
    H5Aclose(a);
  }
  H5Sclose(space);
  H5Tclose(type);
}

const char* kLorColumns = "t,x1,y1,z1,x2,y2,z2";
const char* kLocationColumns = "t,x,y,z,error,n_used";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("schema.h5");
  static const bool silenced = (H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr), true);
  (void)silenced;
  Bytes in{data, size};
  const std::uint8_t flags = in.u8(), flags2 = in.u8();
  const bool lors = flags & 1;
  const hsize_t rows = in.u8() % 48, cols = in.u8() % 14;
  // Column names: the standard list, or fuzzer text, or the standard list plus fuzzer text.
  std::string columns = lors ? kLorColumns : kLocationColumns;
  const std::uint8_t how = in.u8() % 3;
  if (how == 1) columns = in.text(64);
  if (how == 2) columns += "," + in.text(24);
  const std::string units = in.text(64);
  const std::string kind = (flags2 & 1) ? in.text(12) : (lors ? "lors" : "locations");
  const std::string schema = (flags2 & 2) ? in.text(16) : "peptflow-1";
  const double rows_attr = in.f64();
  std::vector<double> values(rows * cols);
  const bool sorted_times = flags2 & 4;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::uint8_t mode = in.u8();
    values[i] = mode < 200 ? static_cast<double>(mode) * 0.5 : in.f64();  // mostly tame numbers
    if (sorted_times && i % cols == 0) values[i] = static_cast<double>(i);
  }

  const auto& path = file.path();
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) std::abort();
  if (flags & 2) text_attribute(f, "schema", schema, flags & 64);
  if (flags & 4) text_attribute(f, "kind", kind, flags & 64);
  {
    const int rank = (flags & 128) ? 1 : 2;
    const hsize_t dims[2] = {rows, cols};
    hid_t space = H5Screate_simple(rank, dims, nullptr);
    const hid_t type = (flags2 & 8) ? H5T_STD_I32LE : H5T_IEEE_F64LE;
    hid_t d = H5Dcreate2(f, lors ? "lors" : "locations", type, space, H5P_DEFAULT, H5P_DEFAULT,
                         H5P_DEFAULT);
    if (d >= 0) {
      if (!values.empty() && rank == 2 && !(flags2 & 8))
        H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
      if (flags & 8) text_attribute(d, "columns", columns, flags & 64);
      if (flags & 16) text_attribute(d, "units", units, flags & 64);
      if (flags & 32) {
        hid_t s1 = H5Screate(H5S_SCALAR);
        const bool as_int = flags2 & 16;
        hid_t a = H5Acreate2(d, "rows", as_int ? H5T_STD_I64LE : H5T_IEEE_F64LE, s1, H5P_DEFAULT,
                             H5P_DEFAULT);
        if (as_int) {
          std::int64_t r;  // the same 8 bytes as an integer: any count, negative or huge
          std::memcpy(&r, &rows_attr, 8);
          H5Awrite(a, H5T_NATIVE_INT64, &r);
        } else {
          H5Awrite(a, H5T_NATIVE_DOUBLE, &rows_attr);
        }
        H5Aclose(a);
        H5Sclose(s1);
      }
      H5Dclose(d);
    }
    H5Sclose(space);
  }
  H5Fclose(f);

  const std::size_t chunk = 1 + (flags2 >> 5);
  try {
    peptflow::fuzz::read_hdf5_to_end(path, chunk);
  } catch (const peptflow::Error&) {
  }
  return 0;
}
