// io/hdf5/hdf5_handle.hpp - RAII ownership of HDF5 identifiers, and HDF5 error text.
//
// Private to lib/src/io/hdf5: this is the only place (with the .cpp files beside it)
// that includes hdf5.h.
//
// Threading: Debian's libhdf5 is the serial build, which is not thread-safe. Handles must
// be created, used and destroyed on one thread, and no two threads may call HDF5 at once.
#pragma once

#include <hdf5.h>

#include <string>
#include <utility>

namespace peptflow::io::hdf5 {

/// Owns one HDF5 identifier and releases it with `Close` (H5Fclose, H5Dclose, ...).
template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle() noexcept = default;
  /// Takes ownership of `id` (a negative id, HDF5's failure value, is held as invalid).
  explicit Handle(hid_t id) noexcept : id_(id) {}
  ~Handle() { reset(); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
    }
    return *this;
  }

  hid_t get() const noexcept { return id_; }
  bool valid() const noexcept { return id_ >= 0; }
  explicit operator bool() const noexcept { return valid(); }

  /// Releases the identifier, ignoring failure (for destructors and error paths).
  void reset() noexcept { (void)close(); }
  /// Releases the identifier and says whether HDF5 succeeded. Closing a file is where
  /// HDF5 writes its metadata, so a writer must check this before it commits.
  [[nodiscard]] bool close() noexcept {
    herr_t status = 0;
    if (id_ >= 0) status = Close(id_);
    id_ = H5I_INVALID_HID;
    return status >= 0;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

using File = Handle<H5Fclose>;
using Dataset = Handle<H5Dclose>;
using Dataspace = Handle<H5Sclose>;
using Datatype = Handle<H5Tclose>;
using Attribute = Handle<H5Aclose>;
using PropertyList = Handle<H5Pclose>;
using Group = Handle<H5Gclose>;

/// Turns off HDF5's automatic printing of its error stack (the library never prints);
/// HDF5 failures are reported through error_text() in our exceptions instead.
inline void silence_errors() noexcept { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

/// The most specific message on HDF5's current error stack (e.g. "file signature not
/// found"), then clears the stack. "unknown HDF5 error" if the stack is empty.
std::string error_text();

}  // namespace peptflow::io::hdf5
