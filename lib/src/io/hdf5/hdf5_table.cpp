// The tables of the HDF5 schema (peptflow-1): open_table opens /lors or /locations and checks
// every schema rule, one stage a function (file, kind, shape, chunk cache, columns, units,
// rows).
#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include "io/hdf5/hdf5_schema.hpp"
#include "peptflow/core/batch.hpp"
#include "peptflow/core/error.hpp"

namespace peptflow::io::hdf5 {

namespace fs = std::filesystem;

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

/// The file itself: it exists, is not a folder, has the HDF5 signature, opens.
File open_file(const fs::path& path) {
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
  File file(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file) read_failed(p, "cannot open as HDF5");
  return file;
}

/// Root attributes (schema version, kind) and the datasets present decide the kind read.
DataKind choose_kind(hid_t file, const std::string& p, std::optional<DataKind> want) {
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
    return *want;
  }
  if (declared && has(*declared)) return *declared;
  return has_lors ? DataKind::lors : DataKind::locations;
}

/// Every filter of the dataset must be available to this HDF5 library.
void check_filters(hid_t dcpl, const Table& t, const std::string& p) {
  const int nfilters = H5Pget_nfilters(dcpl);
  for (int k = 0; k < nfilters; ++k) {
    unsigned flags = 0, filter_config = 0;
    std::size_t nvalues = 0;
    char filter_name[64] = {};
    const H5Z_filter_t id =
        H5Pget_filter2(dcpl, static_cast<unsigned>(k), &flags, &nvalues, nullptr,
                       sizeof filter_name, filter_name, &filter_config);
    if (id < 0) read_failed(p, fmt::format("{}: filter {}", t.label, k));
    if (H5Zfilter_avail(id) <= 0)
      throw InputError::in_file(
          p, fmt::format("{} is compressed with filter {} ('{}'), which this HDF5 library lacks",
                         t.label, id, filter_name));
  }
}

/// Type and shape (2-D, numeric, 1..kMaxColumns columns), chunks and filters; fills width,
/// rows, chunk_rows, chunk_bytes and filtered. Returns the bytes of one stored value.
std::size_t read_shape(Table& t, const std::string& p) {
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
    throw InputError::in_file(p, fmt::format("{} has {} columns; at most {} are supported", t.label,
                                             dims[1], kMaxColumns));
  t.width = static_cast<std::size_t>(dims[1]);
  t.rows = dims[0];
  const std::size_t value_bytes = H5Tget_size(type.get());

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
  t.filtered = H5Pget_nfilters(dcpl.get()) > 0;
  check_filters(dcpl.get(), t, p);
  return value_bytes;
}

/// A compressed chunk must stay in the chunk cache while several next() calls read parts
/// of it, or it is decompressed again for each part: hold two chunks (at most 64 MiB).
/// Uncompressed chunks are best read by HDF5 straight from the file into our buffer: a
/// chunk that fits the default 1 MiB cache would otherwise be copied twice (16384-row
/// chunks read at 76 instead of 133 million LoRs/s), so the cache is turned off for them.
void set_chunk_cache(Table& t, const std::string& name, const std::string& p) {
  if (t.chunk_bytes == 0) return;
  PropertyList dapl(H5Pcreate(H5P_DATASET_ACCESS));
  const std::size_t bytes = t.filtered ? std::clamp(2 * t.chunk_bytes, kMiB, 64 * kMiB) : 0;
  if (!dapl || H5Pset_chunk_cache(dapl.get(), t.filtered ? 521 : 0, bytes, 1.0) < 0)
    read_failed(p, "chunk cache");
  t.dataset.reset();
  t.dataset = Dataset(H5Dopen2(t.file.get(), name.c_str(), dapl.get()));
  if (!t.dataset) read_failed(p, fmt::format("{} is not a dataset", t.label));
}

/// The columns by name (the `columns` attribute, else pept's order for a plain array of
/// the core width): file_columns, core_source, extra_source and direct.
void read_columns(Table& t, const std::string& p) {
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
}

/// Units: optional, but a core column in other units than peptflow's would be misread.
void check_units(const Table& t, const std::string& p) {
  auto units_attr = read_attribute_text(t.dataset.get(), "units", p);
  if (!units_attr) return;
  const std::vector<std::string> units = as_list(*units_attr);
  if (units.size() != t.width)
    throw InputError::in_file(p, fmt::format("{}: attribute 'units' has {} entries for {} columns",
                                             t.label, units.size(), t.width));
  const std::vector<std::string_view> core = core_columns(t.kind);
  const std::vector<std::string_view> expected = core_units(t.kind);
  for (std::size_t k = 0; k < core.size(); ++k) {
    if (t.core_source[k] < 0) continue;
    const std::string& u = units[static_cast<std::size_t>(t.core_source[k])];
    if (!u.empty() && u != expected[k])
      throw InputError::in_file(p, fmt::format("{}: column '{}' is in '{}'; peptflow needs '{}'",
                                               t.label, core[k], u, expected[k]));
  }
}

}  // namespace

Table open_table(const fs::path& path, std::optional<DataKind> want) {
  const std::string p = path.string();
  Table t;
  t.file = open_file(path);
  const hid_t file = t.file.get();
  t.kind = choose_kind(file, p, want);
  const std::string name(dataset_name(t.kind));
  t.label = "/" + name;
  t.dataset = Dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT));
  if (!t.dataset) read_failed(p, fmt::format("{} is not a dataset", t.label));
  const std::size_t value_bytes = read_shape(t, p);
  set_chunk_cache(t, name, p);
  read_columns(t, p);
  check_units(t, p);

  // Rows: the attribute says how many rows are valid; more than exist means a broken file.
  if (auto rows = read_rows_attribute(t.dataset.get(), t.label, p)) {
    if (*rows > t.rows)
      throw InputError::in_file(
          p, fmt::format("{}: attribute 'rows' promises {} rows but the dataset has only {}",
                         t.label, *rows, t.rows));
    t.rows = *rows;
  }
  check_storage(t, p, value_bytes);

  const std::vector<std::string_view> core = core_columns(t.kind);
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
