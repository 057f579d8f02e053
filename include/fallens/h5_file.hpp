// RAII wrapper over the HDF5 C API for fallens output files.
//
// Every failure throws h5::Error naming the action, the object and the file, e.g.
//   "h5: cannot open dataset '/runs/000001/h_top' in 'x.h5': <innermost HDF5 reason>"
// HDF5's own error-stack printing is switched off, so nothing is written to stderr.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace fallens::h5 {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An HDF5 hid_t. Spelled as int64_t (what hid_t is since HDF5 1.10) so this header does not drag
// <hdf5.h> into every includer; h5_file.cpp static_asserts that the two agree.
using Id = std::int64_t;

class Group {  // also the root group of a file
 public:
  struct Matrix {
    std::vector<double> data;  // row-major
    size_t rows = 0, cols = 0;
  };

  Group() = default;  // an empty handle: every operation throws
  Group(Group&& o) noexcept : id_(std::exchange(o.id_, -1)), file_(std::move(o.file_)) {}
  Group& operator=(Group&& o) noexcept;
  Group(const Group&) = delete;
  Group& operator=(const Group&) = delete;
  ~Group();

  // Names may be nested ("a/b/c") or absolute ("/a/b"); creating a group, dataset or copy also
  // creates missing intermediate groups. Creating a name that already exists is an Error
  // (datasets are not silently replaced: remove() first).
  Group create_group(const std::string& name);
  Group open_group(const std::string& name) const;
  bool has(const std::string& name) const;  // a link exists at every step of the path
  std::vector<std::string> children() const;  // link names, sorted

  void write(const std::string& name, std::span<const double> values);   // 1-D float64 LE
  void write(const std::string& name, std::span<const int64_t> values);  // 1-D int64 LE
  void write_matrix(const std::string& name, std::span<const double> row_major, size_t rows,
                    size_t cols);  // 2-D float64 LE
  void write_string(const std::string& name, const std::string& text);  // scalar vlen UTF-8

  // Reads check type class and rank: asking for the wrong kind of dataset is an Error.
  std::vector<double> read_doubles(const std::string& name) const;  // any float dataset, rank 1
  std::vector<int64_t> read_int64s(const std::string& name) const;  // integers that fit int64
  Matrix read_matrix(const std::string& name) const;                // any float dataset, rank 2
  std::string read_string(const std::string& name) const;  // scalar string, vlen or fixed length

  // Attributes are scalars on this group; setting an existing one replaces it.
  void set_attr(const std::string& name, double value);
  void set_attr(const std::string& name, int64_t value);
  void set_attr(const std::string& name, const std::string& value);
  void set_attr(const std::string& name, const char* value) { set_attr(name, std::string(value)); }
  // Any other integer (int, size_t, ...) is stored as int64; without this, set_attr(n, 3) would be
  // ambiguous between double and int64_t. Unsigned values beyond int64 throw.
  template <std::integral T>
    requires(!std::same_as<T, bool>)
  void set_attr(const std::string& name, T value) {
    if (!std::in_range<int64_t>(value)) attr_out_of_range(name);
    set_attr(name, static_cast<int64_t>(value));
  }
  void set_attr(const std::string& name, bool) = delete;  // say 0/1 (or a string) explicitly
  // A uint64 attribute, for values that may exceed int64 (a run's seed).
  void set_attr_unsigned(const std::string& name, uint64_t value);
  // A string attribute of dataset `dataset` below this group (a table's column names, where
  // h5py users look for them); setting an existing one replaces it.
  void set_dataset_attr(const std::string& dataset, const std::string& name, const std::string& value);
  bool has_attr(const std::string& name) const;
  double attr_double(const std::string& name) const;
  // NaN if the attribute is absent: a figure added after earlier files were written is unknown
  // in those, not 0.
  double attr_double_or_nan(const std::string& name) const;
  int64_t attr_int(const std::string& name) const;
  std::string attr_string(const std::string& name) const;

  void remove(const std::string& name);  // unlink (HDF5 does not reclaim the space)
  // Deep copy (subgroups, datasets, attributes) of `name` to `dst_name` under dst, which may be
  // in another file.
  void copy_to(const std::string& name, Group& dst, const std::string& dst_name) const;

  std::string path() const;                         // e.g. "/runs/000003"
  const std::string& file_path() const { return file_; }
  Id raw_id() const { return id_; }  // escape hatch for HDF5 calls this wrapper lacks; still owned

 private:
  friend class File;
  Group(Id id, std::string file) : id_(id), file_(std::move(file)) {}
  [[noreturn]] void attr_out_of_range(const std::string& name) const;
  Id id_ = -1;
  std::string file_;
};

class File {
 public:
  static File create(const std::string& path);  // truncates an existing file
  static File open_read(const std::string& path);  // refuses a broken seal (file_seal.hpp)
  static File open_rw(const std::string& path);
  // A file held in memory (HDF5 core driver), e.g. to ship a run's group between MPI ranks as
  // bytes: image() returns the complete file, open_image() reads such bytes back (read-only).
  static File create_in_memory(const std::string& name);
  static File open_image(std::span<const unsigned char> bytes, const std::string& name);
  std::vector<unsigned char> image();

  File() = default;
  File(File&& o) noexcept : id_(std::exchange(o.id_, -1)), path_(std::move(o.path_)) {}
  File& operator=(File&& o) noexcept;
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  ~File();  // closes without throwing; call close() to see errors

  Group root() const;
  const std::string& path() const { return path_; }
  bool is_open() const { return id_ >= 0; }
  void flush();  // everything written so far reaches the file (not necessarily the disk)
  // Releases the file. Groups still open keep the file open until they are destroyed (HDF5 "weak"
  // close), except for AtomicFile, which closes them all. Idempotent.
  void close();

 private:
  friend class AtomicFile;
  File(Id id, std::string path) : id_(id), path_(std::move(path)) {}
  static File create(const std::string& path, bool close_strong);
  Id id_ = -1;
  std::string path_;
};

// Writes to a temporary name in the same directory ("<final>.partial-<pid>"), renames on commit();
// if destroyed without commit() the temporary is removed, so a killed or failed writer never
// leaves a file under the final name that looks whole (a SIGKILLed writer may leave its
// ".partial-<pid>", never the final name). commit() closes every handle into the file, so it is
// complete when renamed; Groups obtained from file() are dead afterwards.
// AtomicFile's temporary name for `final_path` in this process, "<final>.partial-<pid>", which
// require_writable also probes.
std::string partial_path_of(const std::string& final_path);

class AtomicFile {
 public:
  explicit AtomicFile(std::string final_path);  // require_writable() first, then create temporary
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  File& file();  // throws after commit()
  void commit();  // close, seal (file_seal.hpp), rename over final_path (replacing a file atomically)
  const std::string& final_path() const { return final_; }
  const std::string& partial_path() const { return partial_; }

 private:
  std::string final_, partial_;
  File file_;
  bool committed_ = false;
};

// Throws Error("cannot write output '<path>': <reason>") if the directory of path does not exist
// or is not writable (tested by creating and removing AtomicFile's temporary there, so a name
// too long for the file system is caught too), or if path exists and is a directory, not a
// regular file (a pipe, a device) or not writable (read-only, chattr +i). Call before any work
// starts so a long run does not fail at its very end.
void require_writable(const std::string& path);

// Throws Error("cannot write output '<path>': it needs about X kB and '<dir>' has Y kB free",
// in MB from 1 MB on) if the file system of path's directory has less than `bytes` available.
// HDF5 1.10 crashes inside H5Ocopy when a write fails mid-copy, so copies of known size check
// the room first.
void require_free_space(const std::string& path, uintmax_t bytes);

// Flushes the file at path, and the directory entry naming it, to the disk (fsync of both), so
// that what is removed after it cannot outlive it in a crash or power loss. Throws
// Error("cannot flush '<path>' to the disk: <reason>").
void make_durable(const std::string& path);

// True if path ends with a seal (file_seal.hpp) that its bytes no longer match: damaged since
// fallens wrote it. File::open_read refuses such a file. Never throws.
bool seal_is_broken(const std::string& path);

// True if path is an HDF5 file that opens read-only (a truncated file fails). Never throws or
// prints.
bool is_valid_hdf5(const std::string& path);

}  // namespace fallens::h5
