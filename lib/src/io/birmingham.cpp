// TEMPORARY placeholder, replaced by the text readers.
#include "peptflow/io/text.hpp"

#include "peptflow/core/error.hpp"

namespace peptflow::io {
namespace { [[noreturn]] void nb(const std::filesystem::path& p) { throw InputError::in_file(p.string(), "text readers not built yet"); } }
std::unique_ptr<LorReader> open_birmingham(const std::filesystem::path& p) { nb(p); }
SourceInfo probe_birmingham(const std::filesystem::path& p) { nb(p); }
SourceInfo probe_csv(const std::filesystem::path& p) { nb(p); }
std::unique_ptr<LorReader> open_csv_lors(const std::filesystem::path& p) { nb(p); }
std::unique_ptr<LocationReader> open_csv_locations(const std::filesystem::path& p) { nb(p); }
std::unique_ptr<LorWriter> create_csv_lor_writer(const std::filesystem::path& p, const WriteOptions&) { nb(p); }
std::unique_ptr<LocationWriter> create_csv_location_writer(const std::filesystem::path& p, const WriteOptions&) { nb(p); }
}  // namespace peptflow::io
