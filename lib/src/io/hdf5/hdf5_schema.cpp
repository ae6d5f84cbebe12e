#include "io/hdf5/hdf5_schema.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <system_error>

#include "peptflow/core/batch.hpp"
#include "peptflow/core/error.hpp"

namespace peptflow::io::hdf5 {

namespace fs = std::filesystem;

// ---- errors ---------------------------------------------------------------------------

namespace {
struct StackEnds {
  std::string outer, inner;
};
herr_t collect_error(unsigned n, const H5E_error2_t* err, void* data) {
  auto* ends = static_cast<StackEnds*>(data);
  if (err && err->desc) {
    if (n == 0) ends->inner = err->desc;  // walking upward: entry 0 is the innermost
    ends->outer = err->desc;
  }
  return 0;
}
}  // namespace

std::string error_text() {
  StackEnds ends;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_error, &ends);
  H5Eclear2(H5E_DEFAULT);
  if (ends.inner.empty()) return "unknown HDF5 error";
  if (ends.outer == ends.inner) return ends.inner;
  return fmt::format("{} ({})", ends.outer, ends.inner);
}

namespace {

[[noreturn]] void write_failed(const std::string& path, const std::string& what) {
  throw IoError("write", path, fmt::format("{}: {}", what, error_text()));
}

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::string(s.substr(a, b - a));
}

/// Splits "a, b,,c" into {"a","b","","c"} (blanks around names dropped).
std::vector<std::string> split_commas(std::string_view s) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = s.find(',', start);
    parts.push_back(trim(
        s.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return parts;
}

void delete_if_present(hid_t object, const std::string& name, const std::string& path) {
  const htri_t exists = H5Aexists(object, name.c_str());
  if (exists < 0) write_failed(path, fmt::format("attribute '{}'", name));
  if (exists > 0 && H5Adelete(object, name.c_str()) < 0)
    write_failed(path, fmt::format("cannot replace attribute '{}'", name));
}

void write_scalar(hid_t object, const std::string& name, hid_t file_type, hid_t mem_type,
                  const void* value, const std::string& path) {
  delete_if_present(object, name, path);
  Dataspace space(H5Screate(H5S_SCALAR));
  if (!space) write_failed(path, "H5Screate");
  Attribute attr(
      H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr) write_failed(path, fmt::format("cannot create attribute '{}'", name));
  if (H5Awrite(attr.get(), mem_type, value) < 0)
    write_failed(path, fmt::format("cannot write attribute '{}'", name));
}

/// Reads an open attribute as text elements; `supported` false for non-text, non-number types.
std::vector<std::string> read_open_attribute(hid_t attr, const std::string& name,
                                             const std::string& path, bool& supported) {
  supported = true;
  Datatype file_type(H5Aget_type(attr));
  Dataspace space(H5Aget_space(attr));
  if (!file_type || !space) read_failed(path, fmt::format("cannot read attribute '{}'", name));
  const hssize_t npoints = H5Sget_simple_extent_npoints(space.get());
  if (npoints < 0) read_failed(path, fmt::format("cannot read attribute '{}'", name));
  const auto n = static_cast<std::size_t>(npoints);
  std::vector<std::string> out;
  if (n == 0) return out;  // a null dataspace (h5py.Empty)
  const auto failed = [&] { read_failed(path, fmt::format("cannot read attribute '{}'", name)); };

  switch (H5Tget_class(file_type.get())) {
    case H5T_STRING: {
      const H5T_cset_t cset = H5Tget_cset(file_type.get());
      Datatype mem(H5Tcopy(H5T_C_S1));
      if (H5Tis_variable_str(file_type.get()) > 0) {
        H5Tset_size(mem.get(), H5T_VARIABLE);
        H5Tset_cset(mem.get(), cset);
        std::vector<char*> buf(n, nullptr);
        if (H5Aread(attr, mem.get(), buf.data()) < 0) failed();
        for (char* s : buf) out.emplace_back(s ? s : "");
#if H5_VERSION_GE(1, 12, 0)
        H5Treclaim(mem.get(), space.get(), H5P_DEFAULT, buf.data());
#else
        H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, buf.data());
#endif
      } else {
        const std::size_t size = H5Tget_size(file_type.get());
        H5Tset_size(mem.get(), size);
        H5Tset_cset(mem.get(), cset);
        H5Tset_strpad(mem.get(), H5T_STR_NULLPAD);
        std::vector<char> buf(n * size);
        if (H5Aread(attr, mem.get(), buf.data()) < 0) failed();
        const bool space_padded = H5Tget_strpad(file_type.get()) == H5T_STR_SPACEPAD;
        for (std::size_t i = 0; i < n; ++i) {
          std::string s(buf.data() + i * size, size);
          s.resize(std::strlen(s.c_str()));
          if (space_padded)
            while (!s.empty() && s.back() == ' ') s.pop_back();
          out.push_back(std::move(s));
        }
      }
      return out;
    }
    case H5T_INTEGER: {
      if (H5Tget_sign(file_type.get()) == H5T_SGN_NONE) {
        std::vector<unsigned long long> buf(n);
        if (H5Aread(attr, H5T_NATIVE_ULLONG, buf.data()) < 0) failed();
        for (auto v : buf) out.push_back(fmt::format("{}", v));
      } else {
        std::vector<long long> buf(n);
        if (H5Aread(attr, H5T_NATIVE_LLONG, buf.data()) < 0) failed();
        for (auto v : buf) out.push_back(fmt::format("{}", v));
      }
      return out;
    }
    case H5T_FLOAT: {
      std::vector<double> buf(n);
      if (H5Aread(attr, H5T_NATIVE_DOUBLE, buf.data()) < 0) failed();
      for (double v : buf) out.push_back(fmt::format("{}", v));  // shortest round-trip
      return out;
    }
    default:
      supported = false;
      return out;
  }
}

herr_t collect_name(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}

}  // namespace

[[noreturn]] void read_failed(const std::string& path, const std::string& what) {
  throw InputError::in_file(path, fmt::format("{}: {}", what, error_text()));
}

/// A list attribute: a scalar "a,b,c" or a 1-D array of strings {"a","b","c"}.
std::vector<std::string> as_list(const std::vector<std::string>& values) {
  if (values.size() == 1) return split_commas(values.front());
  std::vector<std::string> out;
  out.reserve(values.size());
  for (const auto& v : values) out.push_back(trim(v));
  return out;
}

std::string_view class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "floating-point";
    case H5T_STRING:
      return "string";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ENUM:
      return "enum";
    case H5T_ARRAY:
      return "array";
    case H5T_VLEN:
      return "variable-length";
    case H5T_REFERENCE:
      return "reference";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_BITFIELD:
      return "bitfield";
    case H5T_TIME:
      return "time";
    default:
      return "unknown";
  }
}

// ---- schema names -----------------------------------------------------------------------

std::string_view dataset_name(DataKind kind) noexcept {
  return kind == DataKind::lors ? "lors" : "locations";
}

std::vector<std::string_view> core_columns(DataKind kind) {
  if (kind == DataKind::lors) return {LorBatch::column_names.begin(), LorBatch::column_names.end()};
  return {LocationBatch::column_names.begin(), LocationBatch::column_names.end()};
}

std::vector<std::string_view> core_units(DataKind kind) {
  if (kind == DataKind::lors) return {LorBatch::column_units.begin(), LorBatch::column_units.end()};
  return {LocationBatch::column_units.begin(), LocationBatch::column_units.end()};
}

std::size_t required_core_columns(DataKind kind) noexcept {
  return kind == DataKind::lors ? LorBatch::kCoreColumns : 4;
}

bool has_hdf5_signature(const fs::path& path) noexcept {
  static constexpr unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) return false;
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  // The superblock is at 0 or, after a user block, at 512, 1024, 2048, ...
  for (std::uintmax_t offset = 0; offset + 8 <= size; offset = offset == 0 ? 512 : offset * 2) {
    std::array<char, 8> head{};
    in.seekg(static_cast<std::streamoff>(offset));
    if (!in.read(head.data(), head.size())) return false;
    if (std::memcmp(head.data(), kSignature, 8) == 0) return true;
  }
  return false;
}

// ---- attributes -------------------------------------------------------------------------

void write_text_attribute(hid_t object, const std::string& name, const std::string& value,
                          const std::string& path) {
  // Variable-length UTF-8: h5py reads it as str, and there is no length limit.
  Datatype type(H5Tcopy(H5T_C_S1));
  if (!type || H5Tset_size(type.get(), H5T_VARIABLE) < 0 ||
      H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0)
    write_failed(path, "string type");
  const char* text = value.c_str();
  write_scalar(object, name, type.get(), type.get(), &text, path);
}

void write_double_attribute(hid_t object, const std::string& name, double value,
                            const std::string& path) {
  write_scalar(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, path);
}

void write_uint64_attribute(hid_t object, const std::string& name, std::uint64_t value,
                            const std::string& path) {
  const unsigned long long v = value;
  write_scalar(object, name, H5T_STD_U64LE, H5T_NATIVE_ULLONG, &v, path);
}

std::optional<std::vector<std::string>> read_attribute_text(hid_t object, const std::string& name,
                                                            const std::string& path) {
  const htri_t exists = H5Aexists(object, name.c_str());
  if (exists < 0) read_failed(path, fmt::format("cannot look up attribute '{}'", name));
  if (exists == 0) return std::nullopt;
  Attribute attr(H5Aopen(object, name.c_str(), H5P_DEFAULT));
  if (!attr) read_failed(path, fmt::format("cannot open attribute '{}'", name));
  bool supported = true;
  auto values = read_open_attribute(attr.get(), name, path, supported);
  if (!supported)
    throw InputError::in_file(path,
                              fmt::format("attribute '{}' is neither text nor a number", name));
  return values;
}

std::map<std::string, std::string> read_all_attributes(hid_t object, const std::string& path) {
  std::vector<std::string> names;
  hsize_t index = 0;
  if (H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect_name, &names) < 0)
    read_failed(path, "cannot list attributes");
  std::map<std::string, std::string> out;
  for (const auto& name : names) {
    Attribute attr(H5Aopen(object, name.c_str(), H5P_DEFAULT));
    if (!attr) read_failed(path, fmt::format("cannot open attribute '{}'", name));
    bool supported = true;
    auto values = read_open_attribute(attr.get(), name, path, supported);
    if (supported) out[name] = fmt::format("{}", fmt::join(values, ","));
  }
  return out;
}

}  // namespace peptflow::io::hdf5
