// peptflow/io/hdf5.hpp - peptflow's own HDF5 schema (documented in docs/formats.md).
//
// HDF5 is linked privately: this header exposes only the standard library.
#pragma once

#include <filesystem>
#include <memory>

#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"

namespace peptflow::io {

/// True if `path` starts with the HDF5 signature.
bool is_hdf5_file(const std::filesystem::path& path);

/// Kind (lors/locations), columns, declared rows and attributes, without reading rows.
SourceInfo probe_hdf5(const std::filesystem::path& path);

std::unique_ptr<LorReader> open_hdf5_lors(const std::filesystem::path& path);
std::unique_ptr<LocationReader> open_hdf5_locations(const std::filesystem::path& path);

std::unique_ptr<LorWriter> create_hdf5_lor_writer(const std::filesystem::path& path,
                                                  const WriteOptions& options);
std::unique_ptr<LocationWriter> create_hdf5_location_writer(const std::filesystem::path& path,
                                                            const WriteOptions& options);

}  // namespace peptflow::io
