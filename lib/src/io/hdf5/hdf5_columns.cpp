// Named groups of 1-D float64 columns as HDF5 (peptflow/io/hdf5_columns.hpp).
#include "peptflow/io/hdf5_columns.hpp"

#include <fmt/format.h>

#include <set>

#include "io/hdf5/hdf5_handle.hpp"
#include "io/hdf5/hdf5_schema.hpp"
#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"

namespace peptflow::io {
namespace {

[[noreturn]] void failed(const std::string& path, const std::string& what) {
  throw IoError("write", path, fmt::format("{}: {}", what, hdf5::error_text()));
}

/// A group creation property list without object times.
hdf5::PropertyList untimed(hid_t cls, const std::string& path) {
  hdf5::PropertyList p(H5Pcreate(cls));
  if (!p || H5Pset_obj_track_times(p.get(), 0) < 0) failed(path, "property list");
  return p;
}

void write_column(hid_t group, const Hdf5Column& c, hid_t dcpl, const std::string& path) {
  const hsize_t n = c.values.size();
  hdf5::Dataspace space(H5Screate_simple(1, &n, nullptr));
  if (!space) failed(path, "dataspace");
  hdf5::Dataset set(H5Dcreate2(group, c.name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                               dcpl, H5P_DEFAULT));
  if (!set) failed(path, fmt::format("cannot create dataset '{}'", c.name));
  if (n > 0 &&
      H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.values.data()) < 0)
    failed(path, fmt::format("cannot write dataset '{}'", c.name));
  hdf5::write_text_attribute(set.get(), "units", c.unit, path);
}

}  // namespace

void write_hdf5_columns(const Hdf5ColumnFile& file, const std::filesystem::path& target) {
  std::set<std::string> names;
  for (const auto& g : file.groups)
    if (g.name.empty() || !names.insert(g.name).second)
      throw Error(fmt::format("cannot write {}: group name '{}' is empty or repeated",
                              target.string(), g.name));
  AtomicOutput out(target);
  const std::string path = target.string();
  hdf5::silence_errors();
  {
    hdf5::File f(H5Fcreate(out.temp_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
    if (!f) failed(path, fmt::format("HDF5 cannot create {}", out.temp_path().string()));
    for (const auto& [name, value] : file.text_attributes)
      hdf5::write_text_attribute(f.get(), name, value, path);
    for (const auto& [name, value] : file.number_attributes)
      hdf5::write_double_attribute(f.get(), name, value, path);
    const hdf5::PropertyList gcpl = untimed(H5P_GROUP_CREATE, path);
    const hdf5::PropertyList dcpl = untimed(H5P_DATASET_CREATE, path);
    hdf5::Group parent(
        H5Gcreate2(f.get(), file.parent.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT));
    if (!parent) failed(path, fmt::format("cannot create group '{}'", file.parent));
    for (const auto& g : file.groups) {
      hdf5::Group group(
          H5Gcreate2(parent.get(), g.name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT));
      if (!group) failed(path, fmt::format("cannot create group '{}'", g.name));
      for (const auto& [name, value] : g.attributes)
        hdf5::write_double_attribute(group.get(), name, value, path);
      for (const auto& c : g.columns) write_column(group.get(), c, dcpl.get(), path);
    }
    if (H5Fflush(f.get(), H5F_SCOPE_GLOBAL) < 0) failed(path, "flush");
    if (!f.close()) failed(path, "close");
  }
  out.commit();
}

}  // namespace peptflow::io
