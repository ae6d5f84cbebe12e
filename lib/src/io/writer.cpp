#include "peptflow/io/writer.hpp"

#include <fmt/format.h>

#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/hdf5.hpp"
#include "peptflow/io/text.hpp"

namespace peptflow::io {

std::string_view to_string(CsvDialect d) noexcept {
  return d == CsvDialect::pept ? "pept" : "standard";
}

CsvDialect csv_dialect_from_string(std::string_view name, std::string_view option) {
  if (name == "standard") return CsvDialect::standard;
  if (name == "pept") return CsvDialect::pept;
  throw OptionError(std::string(option),
                    fmt::format("unknown CSV dialect '{}' (standard or pept)", name));
}

Format output_format(const std::filesystem::path& path, const WriteOptions& options) {
  if (options.format == Format::csv || options.format == Format::hdf5) return options.format;
  if (options.format != Format::automatic)
    throw OptionError("--output-format",
                      fmt::format("cannot write {} files", to_string(options.format)));
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".csv" || ext == ".tsv" || ext == ".txt") return Format::csv;
  if (ext == ".h5" || ext == ".hdf5") return Format::hdf5;
  throw OptionError("-o", fmt::format("cannot tell the format of '{}' from its extension "
                                      "(use .csv or .h5)",
                                      path.string()));
}

namespace {
/// An output never replaces one of the files it was made from (`reconstruct X -o X`).
void refuse_overwriting_sources(const std::filesystem::path& path, const WriteOptions& options) {
  refuse_overwriting_input(path,
                           std::vector<std::filesystem::path>(options.provenance.sources.begin(),
                                                              options.provenance.sources.end()));
}
}  // namespace

std::unique_ptr<LorWriter> create_lor_writer(const std::filesystem::path& path,
                                             const WriteOptions& options) {
  refuse_overwriting_sources(path, options);
  if (output_format(path, options) == Format::hdf5) return create_hdf5_lor_writer(path, options);
  return create_csv_lor_writer(path, options);
}

std::unique_ptr<LocationWriter> create_location_writer(const std::filesystem::path& path,
                                                       const WriteOptions& options) {
  refuse_overwriting_sources(path, options);
  if (output_format(path, options) == Format::hdf5)
    return create_hdf5_location_writer(path, options);
  return create_csv_location_writer(path, options);
}

}  // namespace peptflow::io
