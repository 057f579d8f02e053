#pragma once
// Private to the HDF5 sources: owns one hid_t, closed by the function matching its kind
// (H5Dclose, H5Sclose, ...). Shared by h5_file.cpp and the few writers that need C API calls
// the wrapper does not offer (attributes on datasets, string arrays, hard links).
#include <hdf5.h>

#include <string>
#include <utility>

namespace fallens::h5 {

class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), close_(o.close_) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  explicit operator bool() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// The most specific message on HDF5's error stack after a failed call ("" if none); the next
// HDF5 call clears it, so read it first.
std::string last_error_reason();

}  // namespace fallens::h5
