// TEMPORARY placeholder, replaced by the HDF5 reader/writer.
#include "peptflow/io/hdf5.hpp"

#include "peptflow/core/error.hpp"

namespace peptflow::io {
bool is_hdf5_file(const std::filesystem::path&) { return false; }
SourceInfo probe_hdf5(const std::filesystem::path& p) { throw InputError::in_file(p.string(), "HDF5 not built yet"); }
std::unique_ptr<LorReader> open_hdf5_lors(const std::filesystem::path& p) { throw InputError::in_file(p.string(), "HDF5 not built yet"); }
std::unique_ptr<LocationReader> open_hdf5_locations(const std::filesystem::path& p) { throw InputError::in_file(p.string(), "HDF5 not built yet"); }
std::unique_ptr<LorWriter> create_hdf5_lor_writer(const std::filesystem::path& p, const WriteOptions&) { throw InputError::in_file(p.string(), "HDF5 not built yet"); }
std::unique_ptr<LocationWriter> create_hdf5_location_writer(const std::filesystem::path& p, const WriteOptions&) { throw InputError::in_file(p.string(), "HDF5 not built yet"); }
}  // namespace peptflow::io
