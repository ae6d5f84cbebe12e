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

[[noreturn]] void read_failed(const std::string& path, const std::string& what) {
  throw InputError::in_file(path, fmt::format("{}: {}", what, error_text()));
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

// ---- tables -----------------------------------------------------------------------------

namespace {

constexpr std::size_t kMiB = std::size_t{1} << 20;

std::string kind_noun(DataKind kind) { return kind == DataKind::lors ? "LoRs" : "locations"; }

bool link_exists(hid_t file, std::string_view name) {
  return H5Lexists(file, std::string(name).c_str(), H5P_DEFAULT) > 0;
}

/// Reads the `rows` attribute (a non-negative integer) if there is one.
std::optional<std::uint64_t> read_rows_attribute(hid_t dataset, const std::string& label,
                                                 const std::string& path) {
  const htri_t exists = H5Aexists(dataset, "rows");
  if (exists < 0) read_failed(path, fmt::format("{}: cannot look up attribute 'rows'", label));
  if (exists == 0) return std::nullopt;
  Attribute attr(H5Aopen(dataset, "rows", H5P_DEFAULT));
  Datatype type(H5Aget_type(attr.get()));
  Dataspace space(H5Aget_space(attr.get()));
  if (!attr || !type || !space) read_failed(path, fmt::format("{}: attribute 'rows'", label));
  if (H5Tget_class(type.get()) != H5T_INTEGER || H5Sget_simple_extent_npoints(space.get()) != 1)
    throw InputError::in_file(path, fmt::format("{}: attribute 'rows' is not one integer", label));
  long long value = 0;
  if (H5Tget_sign(type.get()) == H5T_SGN_NONE) {
    unsigned long long u = 0;
    if (H5Aread(attr.get(), H5T_NATIVE_ULLONG, &u) < 0)
      read_failed(path, fmt::format("{}: attribute 'rows'", label));
    return u;
  }
  if (H5Aread(attr.get(), H5T_NATIVE_LLONG, &value) < 0)
    read_failed(path, fmt::format("{}: attribute 'rows'", label));
  if (value < 0)
    throw InputError::in_file(path,
                              fmt::format("{}: attribute 'rows' is negative ({})", label, value));
  return static_cast<std::uint64_t>(value);
}

std::optional<double> read_separation(hid_t file, const std::string& path) {
  auto values = read_attribute_text(file, "separation_mm", path);
  if (!values) return std::nullopt;
  if (values->size() != 1)
    throw InputError::in_file(path, "root attribute 'separation_mm' is not one number");
  const std::string& text = values->front();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno != 0 || !std::isfinite(v) || v <= 0)
    throw InputError::in_file(
        path, fmt::format("root attribute 'separation_mm' is '{}', not a positive length", text));
  return v;
}

}  // namespace

namespace {
// As a CSV header; chunks are index entries, reads, decompressed whole; compressed data.
constexpr hsize_t kMaxColumns = 256;
constexpr double kMinChunkValues = 256, kMaxChunkBytes = 1.1e9, kMaxCompression = 1000.0;

/// Refuses tiny chunks (1 x 1: a read and an index entry per value) and huge ones.
void check_chunks(const std::string& p, const std::string& label, const hsize_t dims[2],
                  const hsize_t chunk[2], std::size_t chunk_bytes) {
  const double values = static_cast<double>(dims[0]) * static_cast<double>(dims[1]);
  if (static_cast<double>(chunk[0] * chunk[1]) < kMinChunkValues && values > 65536.0)
    throw InputError::in_file(
        p, fmt::format("{}: chunks of {} x {} values are too small for its {} x {} values (each "
                       "chunk is one read): rewrite it with larger chunks (peptflow convert)",
                       label, chunk[0], chunk[1], dims[0], dims[1]));
  if (static_cast<double>(chunk_bytes) > kMaxChunkBytes)
    throw InputError::in_file(
        p, fmt::format("{}: a chunk of {} bytes (at most 1.1 GB)", label, chunk_bytes));
}

/// Refuses declared rows never written (10^12 rows in a few kB: days of zero rows).
void check_storage(const Table& t, const std::string& p, std::size_t value_bytes) {
  const double declared =
      static_cast<double>(t.rows) * static_cast<double>(t.width) * static_cast<double>(value_bytes);
  if (declared == 0.0) return;
  const auto stored = static_cast<double>(H5Dget_storage_size(t.dataset.get()));
  const double allowed = t.filtered ? stored * kMaxCompression : stored;
  if (declared > allowed + 4096.0)
    throw InputError::in_file(
        p,
        fmt::format("{} declares {} rows ({:.3g} bytes) but the file stores {:.3g} bytes of it{}: "
                    "were the rows never written? (set the 'rows' attribute to those written)",
                    t.label, t.rows, declared, stored, t.filtered ? " (compressed)" : ""));
}
}  // namespace

Table open_table(const fs::path& path, std::optional<DataKind> want) {
  silence_errors();
  const std::string p = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError("open", p, "no such file");
  if (fs::is_directory(path, ec)) throw IoError("read", p, "it is a directory");
  if (!has_hdf5_signature(path)) {
    std::ifstream probe_open(path, std::ios::binary);
    if (!probe_open) throw IoError("open", p, std::strerror(errno));
    throw InputError::in_file(p, "not an HDF5 file (no HDF5 signature)");
  }

  Table t;
  t.file = File(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!t.file) read_failed(p, "cannot open as HDF5");
  const hid_t file = t.file.get();

  // Root attributes: schema version, kind.
  if (auto schema = read_attribute_text(file, "schema", p)) {
    const std::string s = schema->empty() ? "" : schema->front();
    if (s.rfind("peptflow-", 0) == 0 && s != kSchema)
      throw InputError::in_file(
          p, fmt::format("written with schema '{}'; this peptflow reads '{}'", s, kSchema));
  }
  std::optional<DataKind> declared;
  if (auto kind = read_attribute_text(file, "kind", p)) {
    const std::string k = kind->empty() ? "" : kind->front();
    if (k == "lors")
      declared = DataKind::lors;
    else if (k == "locations")
      declared = DataKind::locations;
    else
      throw InputError::in_file(
          p, fmt::format("root attribute 'kind' is '{}' (expected lors or locations)", k));
  }
  const bool has_lors = link_exists(file, "lors");
  const bool has_locations = link_exists(file, "locations");
  const auto has = [&](DataKind k) { return k == DataKind::lors ? has_lors : has_locations; };
  if (!has_lors && !has_locations)
    throw InputError::in_file(p, "has neither a /lors nor a /locations dataset");
  if (want) {
    if (!has(*want)) {
      const DataKind other = *want == DataKind::lors ? DataKind::locations : DataKind::lors;
      throw InputError::in_file(
          p, fmt::format("holds {}, not {} (no /{} dataset)", kind_noun(other), kind_noun(*want),
                         dataset_name(*want)));
    }
    t.kind = *want;
  } else if (declared && has(*declared)) {
    t.kind = *declared;
  } else {
    t.kind = has_lors ? DataKind::lors : DataKind::locations;
  }
  const std::string name(dataset_name(t.kind));
  t.label = "/" + name;

  t.dataset = Dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT));
  if (!t.dataset) read_failed(p, fmt::format("{} is not a dataset", t.label));

  // Type and shape.
  std::size_t value_bytes = 8;
  {
    Datatype type(H5Dget_type(t.dataset.get()));
    if (!type) read_failed(p, t.label);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls != H5T_FLOAT && cls != H5T_INTEGER)
      throw InputError::in_file(
          p, fmt::format("{} holds {} values; expected a 2-D float64 dataset (rows x columns)",
                         t.label, class_name(cls)));
    Dataspace space(H5Dget_space(t.dataset.get()));
    if (!space) read_failed(p, t.label);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank != 2)
      throw InputError::in_file(
          p, fmt::format("{} has rank {}; expected a 2-D dataset (rows x columns)", t.label, rank));
    hsize_t dims[2] = {0, 0};
    H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    if (dims[1] == 0) throw InputError::in_file(p, fmt::format("{} has no columns", t.label));
    if (dims[1] > kMaxColumns)  // as CSV headers: every row is buffered whole
      throw InputError::in_file(p, fmt::format("{} has {} columns; at most {} are supported",
                                               t.label, dims[1], kMaxColumns));
    t.width = static_cast<std::size_t>(dims[1]);
    t.rows = dims[0];
    value_bytes = H5Tget_size(type.get());

    PropertyList dcpl(H5Dget_create_plist(t.dataset.get()));
    if (!dcpl) read_failed(p, t.label);
    if (H5Pget_layout(dcpl.get()) == H5D_CHUNKED) {
      hsize_t chunk[2] = {0, 0};
      if (H5Pget_chunk(dcpl.get(), 2, chunk) != 2)
        read_failed(p, fmt::format("{}: chunk shape", t.label));
      t.chunk_rows = static_cast<std::size_t>(chunk[0]);
      t.chunk_bytes = static_cast<std::size_t>(chunk[0] * chunk[1]) * H5Tget_size(type.get());
      check_chunks(p, t.label, dims, chunk, t.chunk_bytes);
    }
    const int nfilters = H5Pget_nfilters(dcpl.get());
    t.filtered = nfilters > 0;
    for (int k = 0; k < nfilters; ++k) {
      unsigned flags = 0, filter_config = 0;
      std::size_t nvalues = 0;
      char filter_name[64] = {};
      const H5Z_filter_t id =
          H5Pget_filter2(dcpl.get(), static_cast<unsigned>(k), &flags, &nvalues, nullptr,
                         sizeof filter_name, filter_name, &filter_config);
      if (id < 0) read_failed(p, fmt::format("{}: filter {}", t.label, k));
      if (H5Zfilter_avail(id) <= 0)
        throw InputError::in_file(
            p, fmt::format("{} is compressed with filter {} ('{}'), which this HDF5 library lacks",
                           t.label, id, filter_name));
    }
  }

  // A compressed chunk must stay in the chunk cache while several next() calls read parts
  // of it, or it is decompressed again for each part: hold two chunks (at most 64 MiB).
  // Uncompressed chunks are best read by HDF5 straight from the file into our buffer: a
  // chunk that fits the default 1 MiB cache would otherwise be copied twice (16384-row
  // chunks read at 76 instead of 133 million LoRs/s), so the cache is turned off for them.
  if (t.chunk_bytes > 0) {
    PropertyList dapl(H5Pcreate(H5P_DATASET_ACCESS));
    const std::size_t bytes = t.filtered ? std::clamp(2 * t.chunk_bytes, kMiB, 64 * kMiB) : 0;
    if (!dapl || H5Pset_chunk_cache(dapl.get(), t.filtered ? 521 : 0, bytes, 1.0) < 0)
      read_failed(p, "chunk cache");
    t.dataset.reset();
    t.dataset = Dataset(H5Dopen2(file, name.c_str(), dapl.get()));
    if (!t.dataset) read_failed(p, fmt::format("{} is not a dataset", t.label));
  }

  // Columns, by name.
  const std::vector<std::string_view> core = core_columns(t.kind);
  if (auto columns = read_attribute_text(t.dataset.get(), "columns", p)) {
    t.file_columns = as_list(*columns);
    if (t.file_columns.size() != t.width)
      throw InputError::in_file(
          p, fmt::format("{}: attribute 'columns' names {} columns but the dataset has {}", t.label,
                         t.file_columns.size(), t.width));
  } else if (t.width == core.size()) {
    // A plain array written without our attributes: pept's column order is the convention.
    t.file_columns.assign(core.begin(), core.end());
  } else {
    throw InputError::in_file(
        p,
        fmt::format("{} has {} columns and no 'columns' attribute naming them", t.label, t.width));
  }
  for (std::size_t j = 0; j < t.width; ++j) {
    if (t.file_columns[j].empty())
      throw InputError::in_file(p, fmt::format("{}: column {} has an empty name", t.label, j));
    for (std::size_t i = 0; i < j; ++i)
      if (t.file_columns[i] == t.file_columns[j])
        throw InputError::in_file(
            p, fmt::format("{}: column '{}' appears twice", t.label, t.file_columns[j]));
  }
  t.core_source.assign(core.size(), -1);
  for (std::size_t k = 0; k < core.size(); ++k) {
    const auto it = std::find(t.file_columns.begin(), t.file_columns.end(), core[k]);
    if (it != t.file_columns.end()) {
      t.core_source[k] = static_cast<int>(it - t.file_columns.begin());
    } else if (k < required_core_columns(t.kind)) {
      throw InputError::in_file(p, fmt::format("{} has no column '{}' (it has {})", t.label,
                                               core[k], fmt::join(t.file_columns, ",")));
    }
  }
  for (std::size_t j = 0; j < t.width; ++j)
    if (std::find(core.begin(), core.end(), t.file_columns[j]) == core.end())
      t.extra_source.push_back(j);
  t.direct = t.width == core.size();
  for (std::size_t k = 0; k < core.size() && t.direct; ++k)
    t.direct = t.core_source[k] == static_cast<int>(k);

  // Units: optional, but a core column in other units than peptflow's would be misread.
  if (auto units_attr = read_attribute_text(t.dataset.get(), "units", p)) {
    const std::vector<std::string> units = as_list(*units_attr);
    if (units.size() != t.width)
      throw InputError::in_file(
          p, fmt::format("{}: attribute 'units' has {} entries for {} columns", t.label,
                         units.size(), t.width));
    const std::vector<std::string_view> expected = core_units(t.kind);
    for (std::size_t k = 0; k < core.size(); ++k) {
      if (t.core_source[k] < 0) continue;
      const std::string& u = units[static_cast<std::size_t>(t.core_source[k])];
      if (!u.empty() && u != expected[k])
        throw InputError::in_file(p, fmt::format("{}: column '{}' is in '{}'; peptflow needs '{}'",
                                                 t.label, core[k], u, expected[k]));
    }
  }

  // Rows: the attribute says how many rows are valid; more than exist means a broken file.
  if (auto rows = read_rows_attribute(t.dataset.get(), t.label, p)) {
    if (*rows > t.rows)
      throw InputError::in_file(
          p, fmt::format("{}: attribute 'rows' promises {} rows but the dataset has only {}",
                         t.label, *rows, t.rows));
    t.rows = *rows;
  }
  check_storage(t, p, value_bytes);

  t.info.format = Format::hdf5;
  t.info.kind = t.kind;
  t.info.paths = {path};
  t.info.separation_mm = read_separation(file, p);
  t.info.columns.assign(core.begin(), core.end());
  for (std::size_t j : t.extra_source) t.info.columns.push_back(t.file_columns[j]);
  t.info.declared_rows = t.rows;
  t.info.attributes = read_all_attributes(file, p);
  return t;
}

}  // namespace peptflow::io::hdf5
