#include "fallens/h5_file.hpp"

#include "fallens/file_seal.hpp"
#include "h5_handle.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <type_traits>

namespace fallens::h5 {

static_assert(std::is_same_v<hid_t, Id>, "h5_file.hpp spells hid_t as Id; they must agree");

namespace {

// HDF5 prints its error stack to stderr by default; we report through exceptions instead.
// (The setting is process-wide in the serial library; per-thread in thread-safe builds.)
void quiet() {
  // No clean-up at exit: after a failed write (a full disk) HDF5 keeps the file half-closed,
  // and its exit handler's second close of it crashes (seen with HDF5 1.10). The process is
  // ending; the partial file has been removed already.
  static const bool done = (H5dont_atexit(), H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr), true);
  (void)done;
}

herr_t innermost_desc(unsigned, const H5E_error2_t* e, void* out) {
  auto& s = *static_cast<std::string*>(out);
  if (s.empty() && e->desc && *e->desc) s = e->desc;
  return 0;
}

// A failed system call's description carries a time stamp, the buffer address and a line
// break; "error message = '<strerror>'" within it is the part a user needs.
std::string system_reason(const std::string& desc) {
  static constexpr std::string_view kKey = "error message = '";
  const size_t at = desc.find(kKey);
  if (at == std::string::npos) return desc;
  const size_t begin = at + kKey.size(), end = desc.find('\'', begin);
  return end == std::string::npos ? desc : desc.substr(begin, end - begin);
}

// The most specific message on HDF5's error stack ("name already exists", "file signature not
// found"), or "" when the last call did not fail inside HDF5.
std::string hdf5_reason() {
  std::string s;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_desc, &s);
  return system_reason(s);
}

std::string suffix(const std::string& reason) { return reason.empty() ? "" : ": " + reason; }

[[noreturn]] void raise(const std::string& what, const std::string& file, const std::string& reason) {
  throw Error("h5: cannot " + what + " in '" + file + "'" + suffix(reason));
}

[[noreturn]] void raise_file(const std::string& action, const std::string& path,
                             const std::string& reason) {
  throw Error("h5: cannot " + action + " file '" + path + "'" + suffix(reason));
}

// Absolute path of `name` below g, for messages only (so it must not throw itself).
std::string object_path(const Group& g, const std::string& name) {
  if (name.starts_with('/')) return name;
  std::string base;
  try {
    base = g.path();
  } catch (const Error&) {
    return name;
  }
  if (name.empty()) return base;
  return base == "/" ? "/" + name : base + "/" + name;
}

// `reason` is a default argument so the HDF5 stack is read before object_path() makes new calls.
[[noreturn]] void fail(const Group& g, const std::string& action, const std::string& name,
                       const std::string& reason = hdf5_reason()) {
  raise(action + " '" + object_path(g, name) + "'", g.file_path(), reason);
}

[[noreturn]] void fail_attr(const Group& g, const std::string& action, const std::string& name,
                            const std::string& reason = hdf5_reason()) {
  std::string where;
  try {
    where = g.path();
  } catch (const Error&) {
    where.assign(1, '?');  // not = "?": GCC 12 false -Wrestrict
  }
  raise(action + " attribute '" + name + "' of '" + where + "'", g.file_path(), reason);
}


// Link creation that makes missing intermediate groups and records names as UTF-8.
Handle link_plist() {
  Handle p(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(p.get(), 1);
  H5Pset_char_encoding(p.get(), H5T_CSET_UTF8);
  return p;
}

Handle utf8_vlen_string_type() {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

std::string describe(hid_t type) {
  const auto bits = std::to_string(8 * H5Tget_size(type));
  switch (H5Tget_class(type)) {
    case H5T_INTEGER: return (H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + bits;
    case H5T_FLOAT: return "float" + bits;
    case H5T_STRING: return "string";
    default: return "a non-numeric type";
  }
}

// "" if a stored type converts to T without garbage: any float for double; any integer whose whole
// range fits int64 for int64_t (so no uint64).
template <class T>
std::string mismatch(hid_t type) {
  const H5T_class_t c = H5Tget_class(type);
  bool ok;
  if constexpr (std::is_same_v<T, double>) {
    ok = c == H5T_FLOAT;
  } else {
    const size_t size = H5Tget_size(type);
    ok = c == H5T_INTEGER && (H5Tget_sign(type) == H5T_SGN_NONE ? size < 8 : size <= 8);
  }
  if (ok) return {};
  return "stored type is " + describe(type) + ", expected " +
         (std::is_same_v<T, double> ? "floating point" : "an integer that fits int64");
}

template <class T>
hid_t native() {
  return std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
}

template <class T>
hid_t little_endian() {
  return std::is_same_v<T, double> ? H5T_IEEE_F64LE : H5T_STD_I64LE;
}

template <class T>
void write_array(const Group& g, const std::string& name, const T* data, int rank,
                 const hsize_t* dims) {
  Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
  if (!space) fail(g, "create dataspace for dataset", name);
  Handle lcpl = link_plist();
  Handle d(H5Dcreate2(g.raw_id(), name.c_str(), little_endian<T>(), space.get(), lcpl.get(),
                      H5P_DEFAULT, H5P_DEFAULT),
           H5Dclose);
  if (!d) fail(g, "create dataset", name);
  // A zero-length dataset has nothing to write, and its data pointer may be null.
  if (H5Sget_simple_extent_npoints(space.get()) > 0 &&
      H5Dwrite(d.get(), native<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    fail(g, "write dataset", name);
}

template <class T>
std::vector<T> read_array(const Group& g, const std::string& name, int rank,
                          std::vector<hsize_t>& dims) {
  Handle d(H5Dopen2(g.raw_id(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d) fail(g, "open dataset", name);
  Handle type(H5Dget_type(d.get()), H5Tclose);
  Handle space(H5Dget_space(d.get()), H5Sclose);
  if (!type || !space) fail(g, "inspect dataset", name);
  if (auto why = mismatch<T>(type.get()); !why.empty()) fail(g, "read dataset", name, why);
  const int stored_rank = H5Sget_simple_extent_ndims(space.get());
  if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE || stored_rank != rank)
    fail(g, "read dataset", name,
         "stored rank is " + std::to_string(std::max(stored_rank, 0)) + ", expected " +
             std::to_string(rank));
  dims.assign(static_cast<size_t>(rank), 0);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  size_t n = 1;
  for (hsize_t x : dims) n *= static_cast<size_t>(x);
  std::vector<T> out(n);
  if (n > 0 && H5Dread(d.get(), native<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(g, "read dataset", name);
  return out;
}

// Reads a scalar string of either flavour: variable length (what we and h5py write) or fixed
// length (what some tools write). read(mem_type, buffer) is H5Dread or H5Aread. Returns "" on
// success, else the reason.
template <class Read>
std::string read_scalar_string(hid_t type, hid_t space, Read read, std::string& out) {
  if (H5Tget_class(type) != H5T_STRING)
    return "stored type is " + describe(type) + ", expected a string";
  if (H5Sget_simple_extent_type(space) != H5S_SCALAR) return "not a scalar";
  // The type from H5Dget_type/H5Aget_type is already a memory type, so no conversion (and no
  // charset mismatch) is involved.
  if (H5Tis_variable_str(type) > 0) {
    char* p = nullptr;
    if (read(type, &p) < 0) return hdf5_reason();
    out = p ? p : "";
    H5free_memory(p);
  } else {
    std::string buf(H5Tget_size(type), '\0');
    if (read(type, buf.data()) < 0) return hdf5_reason();
    if (H5Tget_strpad(type) == H5T_STR_SPACEPAD)
      buf.erase(buf.find_last_not_of(' ') + 1);
    else
      buf.resize(std::min(buf.find('\0'), buf.size()));
    out = std::move(buf);
  }
  return {};
}

// Attributes hold small mutable metadata (status, counters), so setting one replaces it.
// `fail(action)` throws, naming the object.
template <class Fail>
void put_attr_on(hid_t object, const std::string& name, hid_t file_type, hid_t mem_type,
                 const void* value, Fail&& fail) {
  const htri_t exists = H5Aexists(object, name.c_str());
  if (exists < 0) fail("write");
  if (exists > 0 && H5Adelete(object, name.c_str()) < 0) fail("replace");
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a || H5Awrite(a.get(), mem_type, value) < 0) fail("write");
}

void put_attr(const Group& g, const std::string& name, hid_t file_type, hid_t mem_type,
              const void* value) {
  put_attr_on(g.raw_id(), name, file_type, mem_type, value,
              [&](const char* action) { fail_attr(g, action, name); });
}

Handle open_attr(const Group& g, const std::string& name) {
  Handle a(H5Aopen(g.raw_id(), name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a) fail_attr(g, "open", name);
  return a;
}

template <class T>
T get_attr(const Group& g, const std::string& name) {
  Handle a = open_attr(g, name);
  Handle type(H5Aget_type(a.get()), H5Tclose);
  Handle space(H5Aget_space(a.get()), H5Sclose);
  if (auto why = mismatch<T>(type.get()); !why.empty()) fail_attr(g, "read", name, why);
  if (H5Sget_simple_extent_type(space.get()) != H5S_SCALAR)
    fail_attr(g, "read", name, "not a scalar");
  T v{};
  if (H5Aread(a.get(), native<T>(), &v) < 0) fail_attr(g, "read", name);
  return v;
}


// The directory an output goes into: its parent, or "." for a bare file name.
std::string directory_of(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return dir.empty() ? "." : dir;
}

herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* out) {
  try {
    static_cast<std::vector<std::string>*>(out)->emplace_back(name);
    return 0;
  } catch (...) {
    return -1;  // exceptions must not cross HDF5's C frames
  }
}

}  // namespace

// ---------------------------------------------------------------------------------- Group

Group& Group::operator=(Group&& o) noexcept {
  if (this != &o) {
    Group old(std::move(*this));
    id_ = std::exchange(o.id_, -1);
    file_ = std::move(o.file_);
  }
  return *this;
}

Group::~Group() {
  // The id may already be closed: AtomicFile::commit() closes everything in its file.
  if (id_ >= 0 && H5Iis_valid(id_) > 0) H5Gclose(id_);
}

Group Group::create_group(const std::string& name) {
  Handle lcpl = link_plist();
  const hid_t id = H5Gcreate2(id_, name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) fail(*this, "create group", name);
  return Group(id, file_);
}

Group Group::open_group(const std::string& name) const {
  const hid_t id = H5Gopen2(id_, name.c_str(), H5P_DEFAULT);
  if (id < 0) fail(*this, "open group", name);
  return Group(id, file_);
}

bool Group::has(const std::string& name) const {
  if (H5Iis_valid(id_) <= 0) fail(*this, "look up", name, "group is not open");
  if (name.empty()) return false;
  if (name == "/") return true;
  // H5Lexists fails, rather than answering false, when an intermediate link is missing or is not
  // a group, so check every prefix in turn.
  for (size_t end = name.find('/', 1);; end = name.find('/', end + 1)) {
    const std::string prefix = name.substr(0, end);
    if (!prefix.ends_with('/') && H5Lexists(id_, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (end == std::string::npos) return true;
  }
}

std::vector<std::string> Group::children() const {
  std::vector<std::string> names;
  hsize_t idx = 0;
  if (H5Literate(id_, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &names) < 0)
    fail(*this, "list group", "");
  std::sort(names.begin(), names.end());  // make byte-wise order a guarantee, not an HDF5 detail
  return names;
}

void Group::write(const std::string& name, std::span<const double> values) {
  const hsize_t dims[1] = {values.size()};
  write_array(*this, name, values.data(), 1, dims);
}

void Group::write(const std::string& name, std::span<const int64_t> values) {
  const hsize_t dims[1] = {values.size()};
  write_array(*this, name, values.data(), 1, dims);
}

void Group::write_matrix(const std::string& name, std::span<const double> row_major, size_t rows,
                         size_t cols) {
  if (row_major.size() != rows * cols)
    fail(*this, "write dataset", name,
         std::to_string(row_major.size()) + " values for a " + std::to_string(rows) + "x" +
             std::to_string(cols) + " matrix");
  const hsize_t dims[2] = {rows, cols};
  write_array(*this, name, row_major.data(), 2, dims);
}

void Group::write_string(const std::string& name, const std::string& text) {
  if (text.find('\0') != std::string::npos)
    fail(*this, "write dataset", name, "string contains a NUL byte");  // vlen strings end at NUL
  Handle type = utf8_vlen_string_type();
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle lcpl = link_plist();
  Handle d(H5Dcreate2(id_, name.c_str(), type.get(), space.get(), lcpl.get(), H5P_DEFAULT,
                      H5P_DEFAULT),
           H5Dclose);
  if (!d) fail(*this, "create dataset", name);
  const char* p = text.c_str();
  if (H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) < 0)
    fail(*this, "write dataset", name);
}

std::vector<double> Group::read_doubles(const std::string& name) const {
  std::vector<hsize_t> dims;
  return read_array<double>(*this, name, 1, dims);
}

std::vector<int64_t> Group::read_int64s(const std::string& name) const {
  std::vector<hsize_t> dims;
  return read_array<int64_t>(*this, name, 1, dims);
}

Group::Matrix Group::read_matrix(const std::string& name) const {
  std::vector<hsize_t> dims;
  Matrix m;
  m.data = read_array<double>(*this, name, 2, dims);
  m.rows = static_cast<size_t>(dims[0]);
  m.cols = static_cast<size_t>(dims[1]);
  return m;
}

std::string Group::read_string(const std::string& name) const {
  Handle d(H5Dopen2(id_, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d) fail(*this, "open dataset", name);
  Handle type(H5Dget_type(d.get()), H5Tclose);
  Handle space(H5Dget_space(d.get()), H5Sclose);
  std::string out;
  const auto read = [&](hid_t t, void* buf) {
    return H5Dread(d.get(), t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  };
  if (auto why = read_scalar_string(type.get(), space.get(), read, out); !why.empty())
    fail(*this, "read dataset", name, why);
  return out;
}

void Group::set_attr(const std::string& name, double value) {
  put_attr(*this, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void Group::set_attr(const std::string& name, int64_t value) {
  put_attr(*this, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

void Group::set_attr_unsigned(const std::string& name, uint64_t value) {
  put_attr(*this, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &value);
}

void Group::set_attr(const std::string& name, const std::string& value) {
  if (value.find('\0') != std::string::npos)
    fail_attr(*this, "write", name, "string contains a NUL byte");
  Handle type = utf8_vlen_string_type();
  const char* p = value.c_str();
  put_attr(*this, name, type.get(), type.get(), &p);
}

void Group::set_dataset_attr(const std::string& dataset, const std::string& name,
                             const std::string& value) {
  const std::string where = object_path(*this, dataset);
  const auto fail = [&](const std::string& action, const std::string& reason = hdf5_reason()) {
    raise(action, file_, reason);
  };
  if (value.find('\0') != std::string::npos)
    fail("write attribute '" + name + "' of '" + where + "'", "string contains a NUL byte");
  Handle d(H5Dopen2(id_, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d) fail("open dataset '" + where + "'");
  Handle type = utf8_vlen_string_type();
  const char* p = value.c_str();
  put_attr_on(d.get(), name, type.get(), type.get(), &p, [&](const char* action) {
    fail(std::string(action) + " attribute '" + name + "' of '" + where + "'");
  });
}

void Group::attr_out_of_range(const std::string& name) const {
  fail_attr(*this, "write", name, "value does not fit int64");
}

bool Group::has_attr(const std::string& name) const {
  const htri_t e = H5Aexists(id_, name.c_str());
  if (e < 0) fail_attr(*this, "look up", name);
  return e > 0;
}

double Group::attr_double(const std::string& name) const { return get_attr<double>(*this, name); }

double Group::attr_double_or_nan(const std::string& name) const {
  return has_attr(name) ? attr_double(name) : std::numeric_limits<double>::quiet_NaN();
}

int64_t Group::attr_int(const std::string& name) const { return get_attr<int64_t>(*this, name); }

std::string Group::attr_string(const std::string& name) const {
  Handle a = open_attr(*this, name);
  Handle type(H5Aget_type(a.get()), H5Tclose);
  Handle space(H5Aget_space(a.get()), H5Sclose);
  std::string out;
  const auto read = [&](hid_t t, void* buf) { return H5Aread(a.get(), t, buf); };
  if (auto why = read_scalar_string(type.get(), space.get(), read, out); !why.empty())
    fail_attr(*this, "read", name, why);
  return out;
}

void Group::remove(const std::string& name) {
  if (H5Ldelete(id_, name.c_str(), H5P_DEFAULT) < 0) fail(*this, "remove", name);
}

void Group::copy_to(const std::string& name, Group& dst, const std::string& dst_name) const {
  Handle lcpl = link_plist();
  // H5Ocopy is deep by default: subgroups, datasets and attributes, across files too.
  if (H5Ocopy(id_, name.c_str(), dst.id_, dst_name.c_str(), H5P_DEFAULT, lcpl.get()) < 0) {
    const std::string reason = hdf5_reason();
    throw Error("h5: cannot copy '" + object_path(*this, name) + "' in '" + file_ + "' to '" +
                object_path(dst, dst_name) + "' in '" + dst.file_ + "'" + suffix(reason));
  }
}

std::string Group::path() const {
  const ssize_t n = H5Iget_name(id_, nullptr, 0);
  if (n < 0) raise("get the path of a group", file_, hdf5_reason());
  std::string s(static_cast<size_t>(n), '\0');
  H5Iget_name(id_, s.data(), s.size() + 1);  // writes n chars plus the terminator std::string has
  return s;
}

// ---------------------------------------------------------------------------------- File

File& File::operator=(File&& o) noexcept {
  if (this != &o) {
    File old(std::move(*this));
    id_ = std::exchange(o.id_, -1);
    path_ = std::move(o.path_);
  }
  return *this;
}

File::~File() {
  if (id_ >= 0) H5Fclose(id_);
}

// The HDF5 1.8 file format, readable by HDF5 1.8 and later (h5py, h5dump, MATLAB): its object
// headers, B-trees and heaps carry checksums, which HDF5 checks when it reads them, so a file
// damaged on disk or in transfer is refused with an error. The default, the 1.6 format, has no
// checksums, and HDF5 1.10 can crash on such a file's damaged headers.
static void with_checksummed_metadata(hid_t fapl) { H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18); }

File File::create(const std::string& path) { return create(path, false); }

File File::create(const std::string& path, bool close_strong) {
  quiet();
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_fclose_degree(fapl.get(), close_strong ? H5F_CLOSE_STRONG : H5F_CLOSE_WEAK);
  with_checksummed_metadata(fapl.get());
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (id < 0) raise_file("create", path, hdf5_reason());
  return File(id, path);
}

File File::create_in_memory(const std::string& name) {
  quiet();
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  // Core driver without a backing store: the file lives in memory until image() copies it out.
  // It keeps the default format, not with_checksummed_metadata's: HDF5 1.10.8 refuses its own
  // image of a 1.8-format in-memory file ("incorrect metadata checksum"). Its objects take the
  // 1.8 format when copied into a file made by create().
  H5Pset_fapl_core(fapl.get(), 1 << 16, 0);
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  const hid_t id = H5Fcreate(name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (id < 0) raise_file("create in memory", name, hdf5_reason());
  return File(id, name);
}

std::vector<unsigned char> File::image() {
  flush();
  const ssize_t n = H5Fget_file_image(id_, nullptr, 0);
  if (n < 0) raise_file("take the image of", path_, hdf5_reason());
  std::vector<unsigned char> bytes(static_cast<size_t>(n));
  if (H5Fget_file_image(id_, bytes.data(), bytes.size()) < 0)
    raise_file("take the image of", path_, hdf5_reason());
  return bytes;
}

File File::open_image(std::span<const unsigned char> bytes, const std::string& name) {
  quiet();
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_fapl_core(fapl.get(), 1 << 16, 0);
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  // HDF5 copies the buffer, so the caller's bytes may go away after this call.
  if (H5Pset_file_image(fapl.get(), const_cast<unsigned char*>(bytes.data()), bytes.size()) < 0)
    raise_file("load the image of", name, hdf5_reason());
  const hid_t id = H5Fopen(name.c_str(), H5F_ACC_RDONLY, fapl.get());
  if (id < 0) raise_file("open the image of", name, hdf5_reason());
  return File(id, name);
}

std::string last_error_reason() { return hdf5_reason(); }

File File::open_read(const std::string& path) {
  quiet();
  // Before HDF5 reads any of the file.
  if (seal_is_broken(path)) raise_file("open", path, "damaged: " + std::string(kBrokenSealReason));
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) {
    // HDF5's words for a file that is something else; the python tools say it the same way.
    const std::string reason = hdf5_reason();
    raise_file("open", path, reason.find("signature not found") != std::string::npos ? "not an HDF5 file" : reason);
  }
  return File(id, path);
}

File File::open_rw(const std::string& path) {
  quiet();
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (id < 0) raise_file("open (read-write)", path, hdf5_reason());
  return File(id, path);
}

Group File::root() const {
  const hid_t id = H5Gopen2(id_, "/", H5P_DEFAULT);
  if (id < 0) raise("open group '/'", path_, hdf5_reason());
  return Group(id, path_);
}

void File::flush() {
  if (H5Fflush(id_, H5F_SCOPE_GLOBAL) < 0) raise_file("flush", path_, hdf5_reason());
}

void File::close() {
  if (id_ < 0) return;
  if (H5Fclose(std::exchange(id_, -1)) < 0) raise_file("close", path_, hdf5_reason());
}

// ---------------------------------------------------------------------------------- AtomicFile

std::string partial_path_of(const std::string& final_path) {
  return final_path + ".partial-" + std::to_string(::getpid());
}

AtomicFile::AtomicFile(std::string final_path)
    : final_(std::move(final_path)), partial_(partial_path_of(final_)) {
  require_writable(final_);
  // Strong close: commit() must not leave the file open through a Group the caller still holds.
  file_ = File::create(partial_, true);
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  try {
    file_.close();
  } catch (const Error&) {
    // Being discarded anyway.
  }
  std::remove(partial_.c_str());
}

File& AtomicFile::file() {
  if (committed_) throw Error("h5: file '" + final_ + "' is already committed");
  return file_;
}

void AtomicFile::commit() {
  if (committed_) return;
  file_.close();  // on failure the destructor removes the partial file
  try {
    append_seal(partial_);
  } catch (const std::runtime_error& e) {
    throw Error(std::string("h5: ") + e.what());
  }
  if (std::rename(partial_.c_str(), final_.c_str()) != 0)
    throw Error("h5: cannot rename '" + partial_ + "' to '" + final_ +
                "': " + std::generic_category().message(errno));
  committed_ = true;
}

void make_durable(const std::string& path) {
  const auto flush = [&](const std::string& what, int flags) {
    const int fd = ::open(what.c_str(), flags | O_CLOEXEC);
    if (fd < 0 || ::fsync(fd) != 0) {
      const int err = errno;
      if (fd >= 0) ::close(fd);
      throw Error("cannot flush '" + path + "' to the disk: " + (what == path ? "" : "its directory: ") +
                  std::generic_category().message(err));
    }
    ::close(fd);
  };
  flush(path, O_RDONLY);
  flush(directory_of(path), O_RDONLY | O_DIRECTORY);
}

// ---------------------------------------------------------------------------------- checks

void require_writable(const std::string& path) {
  const auto fail = [&](const std::string& reason) {
    throw Error("cannot write output '" + path + "': " + reason);
  };
  const std::string dir = directory_of(path);
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) fail("directory '" + dir + "' does not exist");
    fail("cannot access directory '" + dir + "' (" + std::generic_category().message(errno) + ")");
  }
  if (!S_ISDIR(st.st_mode)) fail("'" + dir + "' is not a directory");
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) fail("it is a directory");
    // The output replaces the file by a rename: a device or a pipe would be swapped for it.
    if (!S_ISREG(st.st_mode)) fail("it exists and is not a regular file");
    if (::access(path.c_str(), W_OK) != 0)  // read-only or immutable (chattr +i): not ours to replace
      fail("the existing file is not writable (" + std::generic_category().message(errno) + ")");
  }
  // Permission bits do not tell (root, ACLs, read-only mounts, quotas): really create a file,
  // under AtomicFile's own temporary name ("<path>.partial-<pid>"), so that a name too long for
  // the file system fails here and not after the run. One that exists is a dead writer's
  // leftover, which AtomicFile truncates: the directory decides.
  const std::string probe = partial_path_of(path);
  if (::access(probe.c_str(), F_OK) == 0) {
    if (::access(dir.c_str(), W_OK) != 0)
      fail("directory '" + dir + "' is not writable (" + std::generic_category().message(errno) + ")");
    return;
  }
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0 && errno == ENAMETOOLONG)
    fail("the name is too long for the file system (with the temporary suffix '.partial-<pid>')");
  if (fd < 0)  // the reason as the system gives it: procfs says ENOENT, a read-only mount EROFS
    fail("cannot create a file in directory '" + dir + "' (" + std::generic_category().message(errno) + ")");
  ::close(fd);
  ::unlink(probe.c_str());
}

void require_free_space(const std::string& path, uintmax_t bytes) {
  const std::string dir = directory_of(path);
  std::error_code ec;
  const std::filesystem::space_info room = std::filesystem::space(dir, ec);
  if (ec || room.available >= bytes) return;  // unknown room: the write itself will tell
  const auto size_text = [](uintmax_t b) {
    char text[32];
    if (b < 1000000)
      std::snprintf(text, sizeof text, "%.0f kB", static_cast<double>(b) / 1e3);
    else
      std::snprintf(text, sizeof text, "%.1f MB", static_cast<double>(b) / 1e6);
    return std::string(text);
  };
  throw Error("cannot write output '" + path + "': it needs about " + size_text(bytes) + " and '" +
              dir + "' has " + size_text(room.available) + " free");
}

// Each file is checked once while it stays the same file (device, inode, size, change time):
// an ensemble opens a shard once per run it copies, and a caller that asks before open_read does
// not make it read the file twice. fallens never changes a file it reads; a change of the same
// size by another program within one tick of a coarse ctime (kernels before 6.13) would go unseen
// by a process that had checked the file already.
bool seal_is_broken(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return false;  // H5Fopen names the reason
  struct Identity {
    dev_t dev;
    ino_t ino;
    off_t size;
    time_t sec;
    long nsec;
    bool operator==(const Identity&) const = default;
  };
  const Identity id{st.st_dev, st.st_ino, st.st_size, st.st_ctim.tv_sec, st.st_ctim.tv_nsec};
  static std::mutex mutex;
  static std::map<std::string, Identity> checked;
  {
    std::lock_guard lock(mutex);
    if (const auto it = checked.find(path); it != checked.end() && it->second == id) return false;
  }
  const SealState seal = check_seal(path);
  if (seal == SealState::broken) return true;
  if (seal == SealState::unreadable) return false;  // H5Fopen names the reason; check again next time
  std::lock_guard lock(mutex);
  checked[path] = id;
  return false;
}

bool is_valid_hdf5(const std::string& path) {
  quiet();
  // The signature alone is not enough: a writer killed mid-file leaves a valid signature but a
  // truncated file, which H5Fopen rejects.
#if H5_VERSION_GE(1, 12, 0)
  if (H5Fis_accessible(path.c_str(), H5P_DEFAULT) <= 0) return false;
#else
  if (H5Fis_hdf5(path.c_str()) <= 0) return false;
#endif
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) return false;
  H5Fclose(id);
  return true;
}

}  // namespace fallens::h5
