// io/hdf5/hdf5_schema.hpp - the peptflow-1 HDF5 schema: names, attributes, and opening a
// table (the /lors or /locations dataset) with its columns mapped onto a batch's columns.
//
// The schema is documented for users in docs/formats-hdf5.md; keep the two in step.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/hdf5/hdf5_handle.hpp"
#include "peptflow/io/format.hpp"

namespace peptflow::io::hdf5 {

/// Value of the root attribute `schema`.
inline constexpr std::string_view kSchema = "peptflow-1";

/// Root attributes that peptflow manages itself; set_attribute() may not replace them.
inline constexpr std::string_view kReservedRootAttributes[] = {"peptflow_version", "schema", "kind",
                                                               "separation_mm"};

/// Dataset name (without the leading '/') of a kind: "lors" or "locations".
std::string_view dataset_name(DataKind kind) noexcept;

/// The core column names and units of a kind (LorBatch / LocationBatch order).
std::vector<std::string_view> core_columns(DataKind kind);
std::vector<std::string_view> core_units(DataKind kind);
/// How many of the leading core columns a file must have: all 7 for LoRs; t,x,y,z for
/// locations (error and n_used are filled with 0, "unknown", when a file lacks them).
std::size_t required_core_columns(DataKind kind) noexcept;

/// True if the HDF5 superblock signature is at byte 0 or at 512, 1024, 2048, ... (HDF5
/// allows a user block before it). False for files that cannot be read.
bool has_hdf5_signature(const std::filesystem::path& path) noexcept;

// ---- attributes (writing: throw IoError("write", path, ...)) ---------------------------

/// Creates or replaces the scalar variable-length UTF-8 string attribute `name` on `object`.
void write_text_attribute(hid_t object, const std::string& name, const std::string& value,
                          const std::string& path);
/// Creates or replaces the scalar float64 attribute `name`.
void write_double_attribute(hid_t object, const std::string& name, double value,
                            const std::string& path);
/// Creates or replaces the scalar uint64 attribute `name`.
void write_uint64_attribute(hid_t object, const std::string& name, std::uint64_t value,
                            const std::string& path);

// ---- attributes (reading: throw InputError naming path) -------------------------------

/// The elements of attribute `name` of `object` as text: strings as stored (fixed or
/// variable length, trailing NULs/blanks dropped), integers in decimal, floats in shortest
/// round-trip form. Empty optional if there is no such attribute; other types -> InputError.
std::optional<std::vector<std::string>> read_attribute_text(hid_t object, const std::string& name,
                                                            const std::string& path);
/// Every attribute of `object` whose value can be shown as text, name -> value (array
/// elements joined with ','); attributes of other types are skipped.
std::map<std::string, std::string> read_all_attributes(hid_t object, const std::string& path);

/// Throws InputError "PATH: WHAT: <the HDF5 error stack's ends>".
[[noreturn]] void read_failed(const std::string& path, const std::string& what);
/// A list attribute: a scalar "a,b,c" or a 1-D array of strings {"a","b","c"}, trimmed.
std::vector<std::string> as_list(const std::vector<std::string>& values);
/// "integer", "floating-point", "string", ...: an HDF5 type class for messages.
std::string_view class_name(H5T_class_t c);

// ---- tables (hdf5_table.cpp) ------------------------------------------------------------

/// An opened /lors or /locations dataset, validated, with its columns mapped.
struct Table {
  File file;
  Dataset dataset;
  DataKind kind = DataKind::lors;
  std::string label;                      ///< "/lors" or "/locations", for messages
  std::uint64_t rows = 0;                 ///< rows to deliver (the `rows` attribute, else all)
  std::size_t width = 0;                  ///< columns in the file
  std::vector<std::string> file_columns;  ///< names in file order
  /// For each core column (batch order): its column index in the file, or -1 if the file
  /// lacks it (only optional core columns can be missing).
  std::vector<int> core_source;
  /// File column indices of the extra columns, in file order.
  std::vector<std::size_t> extra_source;
  /// True if the file's columns are exactly the core columns in batch order, so rows can
  /// be read straight into a batch's row-major storage.
  bool direct = false;
  std::size_t chunk_rows = 0;  ///< rows per chunk; 0 if the dataset is not chunked
  std::size_t chunk_bytes = 0;
  bool filtered = false;  ///< compressed or otherwise filtered
  SourceInfo info;        ///< what probe_hdf5() reports
};

/// Opens `path` and its table. With `want`, the file must hold that kind (InputError
/// "holds locations, not LoRs" otherwise); without, the kind is taken from the root
/// attribute `kind`, else from the dataset that exists. Every schema rule is checked
/// here: rank 2, numeric type, `columns` / `units` consistent with the width, required
/// columns present, `rows` not larger than the dataset. Throws IoError / InputError.
Table open_table(const std::filesystem::path& path, std::optional<DataKind> want);

/// True if every value of [p, p + n) is finite, what a peptflow file holds (its reader and
/// its writer check with this). Inf and NaN are the doubles whose exponent bits are all
/// ones: for them, and only for them, (bits & exponent) + 2^52 carries into the sign bit;
/// OR-ing these sums keeps the loop free of branches and 64-bit compares, so that it
/// vectorises even with SSE2.
inline bool all_finite(const double* p, std::size_t n) noexcept {
  constexpr std::uint64_t kExponent = 0x7ff0000000000000ULL;
  constexpr std::uint64_t kCarry = 0x0010000000000000ULL;
  std::uint64_t flags = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t bits;
    std::memcpy(&bits, p + i, sizeof bits);
    flags |= (bits & kExponent) + kCarry;
  }
  return (flags >> 63) == 0;
}

}  // namespace peptflow::io::hdf5
