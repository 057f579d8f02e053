#include "fallens/h5_file.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using fallens::h5::AtomicFile;
using fallens::h5::Error;
using fallens::h5::File;
using fallens::h5::Group;

namespace {

// Each test gets its own fresh directory, removed afterwards.
class H5File : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "fallens-h5-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string at(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no h5::Error thrown)";
}

bool have_h5dump() { return std::system("command -v h5dump >/dev/null 2>&1") == 0; }

}  // namespace

TEST_F(H5File, RoundTripsEveryDatasetType) {
  const std::vector<double> d = {1.5, -2.25, 1e-300, 6.02e23};
  const std::vector<int64_t> i = {0, -1, INT64_MAX, INT64_MIN};
  const std::vector<double> m = {0, 1, 2, 3, 10, 11, 12, 13, 20, 21, 22, 23};
  const std::string yaml = "scene: chute\nwalls:\n  - {mu: 0.3}\n# ünïcødé, 日本語, ε = 1e-3\n\n";
  {
    File f = File::create(at("rt.h5"));
    Group r = f.root();
    r.write("d", d);
    r.write("i", i);
    r.write("d_empty", std::vector<double>{});
    r.write("i_empty", std::vector<int64_t>{});
    r.write_matrix("m", m, 3, 4);
    r.write_matrix("m_empty", std::vector<double>{}, 0, 4);
    r.write_string("yaml", yaml);
    r.write_string("empty_string", "");
    r.write("deep/er/d", d);  // intermediate groups are created
    f.close();
  }
  File f = File::open_read(at("rt.h5"));
  const Group r = f.root();
  EXPECT_EQ(r.read_doubles("d"), d);
  EXPECT_EQ(r.read_int64s("i"), i);
  EXPECT_TRUE(r.read_doubles("d_empty").empty());
  EXPECT_TRUE(r.read_int64s("i_empty").empty());
  const Group::Matrix mm = r.read_matrix("m");
  EXPECT_EQ(mm.rows, 3u);
  EXPECT_EQ(mm.cols, 4u);
  EXPECT_EQ(mm.data, m);
  const Group::Matrix me = r.read_matrix("m_empty");
  EXPECT_EQ(me.rows, 0u);
  EXPECT_EQ(me.cols, 4u);
  EXPECT_TRUE(me.data.empty());
  EXPECT_EQ(r.read_string("yaml"), yaml);
  EXPECT_EQ(r.read_string("empty_string"), "");
  EXPECT_EQ(r.read_doubles("/deep/er/d"), d);
  EXPECT_EQ(r.open_group("deep").read_doubles("er/d"), d);
}

TEST_F(H5File, AttributesOfAllThreeTypes) {
  {
    File f = File::create(at("a.h5"));
    Group g = f.root().create_group("run");
    g.set_attr("dt", 0.125);
    g.set_attr("steps", int64_t{1} << 40);
    g.set_attr("n", 3);                  // int literal: stored as int64, not ambiguous
    g.set_attr("count", size_t{7});      // unsigned that fits
    g.set_attr("status", "running");     // const char*: a string, not a bool
    g.set_attr("status", std::string("done\nline 2"));  // replaces
    EXPECT_EQ(error_of([&] { g.set_attr("huge", UINT64_MAX); }),
              "h5: cannot write attribute 'huge' of '/run' in '" + at("a.h5") + "': value does not fit int64");
  }
  File f = File::open_read(at("a.h5"));
  const Group g = f.root().open_group("run");
  EXPECT_TRUE(g.has_attr("dt"));
  EXPECT_FALSE(g.has_attr("nope"));
  EXPECT_FALSE(g.has_attr("huge"));
  EXPECT_EQ(g.attr_double("dt"), 0.125);
  EXPECT_EQ(g.attr_int("steps"), int64_t{1} << 40);
  EXPECT_EQ(g.attr_int("n"), 3);
  EXPECT_EQ(g.attr_int("count"), 7);
  EXPECT_EQ(g.attr_string("status"), "done\nline 2");
  const std::string in = "' of '/run' in '" + at("a.h5") + "': ";
  EXPECT_EQ(error_of([&] { g.attr_double("steps"); }),
            "h5: cannot read attribute 'steps" + in + "stored type is int64, expected floating point");
  EXPECT_EQ(error_of([&] { g.attr_int("dt"); }),
            "h5: cannot read attribute 'dt" + in + "stored type is float64, expected an integer that fits int64");
  EXPECT_EQ(error_of([&] { g.attr_string("dt"); }),
            "h5: cannot read attribute 'dt" + in + "stored type is float64, expected a string");
  // After the last ": " comes HDF5's own innermost error description (here HDF5 1.10).
  EXPECT_EQ(error_of([&] { g.attr_double("missing"); }),
            "h5: cannot open attribute 'missing" + in + "can't locate attribute: 'missing'");
}

TEST_F(H5File, DatasetAttributeIsWrittenReplacedAndItsFailuresGiveHdf5sReason) {
  {
    File f = File::create(at("d.h5"));
    Group g = f.root().create_group("s");
    g.write("table", std::vector<double>{1.0, 2.0});
    g.set_dataset_attr("table", "columns", "a,b");
    g.set_dataset_attr("table", "columns", "a,b,c");  // replaces
    EXPECT_EQ(error_of([&] { g.set_dataset_attr("missing", "columns", "a"); }),
              "h5: cannot open dataset '/s/missing' in '" + at("d.h5") + "': object 'missing' doesn't exist");
  }
  File f = File::open_read(at("d.h5"));
  char* value = nullptr;
  const hid_t a = H5Aopen_by_name(f.root().raw_id(), "s/table", "columns", H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  const hid_t type = H5Aget_type(a);
  ASSERT_GE(H5Aread(a, type, &value), 0);
  EXPECT_STREQ(value, "a,b,c");
  H5free_memory(value);
  H5Tclose(type);
  H5Aclose(a);
  Group g = f.root().open_group("s");
  EXPECT_EQ(error_of([&] { g.set_dataset_attr("table", "columns", "x"); }),
            "h5: cannot replace attribute 'columns' of '/s/table' in '" + at("d.h5") + "': no write intent on file");
}

TEST_F(H5File, NestedGroupsAndChildren) {
  File f = File::create(at("g.h5"));
  Group r = f.root();
  Group c = r.create_group("a/b/c");
  EXPECT_EQ(c.path(), "/a/b/c");
  EXPECT_EQ(r.path(), "/");
  r.create_group("runs/000003");
  r.create_group("runs/000001");
  r.open_group("runs").write("zeta", std::vector<double>{1.0});
  r.open_group("runs").create_group("000002");
  EXPECT_TRUE(r.has("a"));
  EXPECT_TRUE(r.has("a/b/c"));
  EXPECT_TRUE(r.has("/a/b"));
  EXPECT_TRUE(r.has("runs/zeta"));
  EXPECT_FALSE(r.has("a/x/y"));        // missing intermediate: false, not an error
  EXPECT_FALSE(r.has("runs/zeta/x"));  // a dataset in the middle
  EXPECT_FALSE(r.has("nope"));
  EXPECT_TRUE(r.open_group("a").has("b/c"));
  EXPECT_EQ(r.children(), (std::vector<std::string>{"a", "runs"}));
  EXPECT_EQ(r.open_group("runs").children(),
            (std::vector<std::string>{"000001", "000002", "000003", "zeta"}));
  EXPECT_EQ(r.open_group("runs/000003").path(), "/runs/000003");
  EXPECT_TRUE(c.children().empty());
  EXPECT_THROW(r.create_group("a/b"), Error);  // exists
  EXPECT_THROW(r.open_group("runs/zeta"), Error);  // a dataset
  r.remove("runs/000002");
  EXPECT_FALSE(r.has("runs/000002"));
  EXPECT_THROW(r.remove("runs/000002"), Error);
}

TEST_F(H5File, CopyToDeepCopiesIntoAnotherFile) {
  File src = File::create(at("src.h5"));
  Group run = src.root().create_group("runs/000001");
  run.set_attr("seed", int64_t{42});
  run.set_attr("scene", "chute.yaml");
  run.write("h_top", std::vector<double>{1, 2, 3});
  run.write_string("config", "a: 1\nb: 2\n");
  Group sub = run.create_group("snapshots/0");
  sub.write_matrix("x", std::vector<double>{1, 2, 3, 4, 5, 6}, 2, 3);
  sub.set_attr("t", 0.5);

  File dst = File::create(at("dst.h5"));
  Group dr = dst.root();
  src.root().copy_to("runs/000001", dr, "merged/000007");
  src.close();
  fs::remove(at("src.h5"));  // the copy must not depend on the source
  dst.close();

  File f = File::open_read(at("dst.h5"));
  const Group c = f.root().open_group("merged/000007");
  EXPECT_EQ(c.attr_int("seed"), 42);
  EXPECT_EQ(c.attr_string("scene"), "chute.yaml");
  EXPECT_EQ(c.read_doubles("h_top"), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(c.read_string("config"), "a: 1\nb: 2\n");
  const Group::Matrix m = c.open_group("snapshots/0").read_matrix("x");
  EXPECT_EQ(m.rows, 2u);
  EXPECT_EQ(m.cols, 3u);
  EXPECT_EQ(m.data, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(c.open_group("snapshots/0").attr_double("t"), 0.5);
}

TEST_F(H5File, AtomicFileAppearsOnlyOnCommit) {
  const std::string final_path = at("out.h5");
  AtomicFile af(final_path);
  EXPECT_EQ(af.partial_path(), final_path + ".partial-" + std::to_string(::getpid()));
  Group r = af.file().root();  // deliberately still alive at commit()
  r.write("x", std::vector<double>{1, 2});
  r.set_attr("status", "complete");
  af.file().flush();
  EXPECT_FALSE(fs::exists(final_path));
  EXPECT_TRUE(fs::exists(af.partial_path()));
  af.commit();
  EXPECT_TRUE(fs::exists(final_path));
  EXPECT_FALSE(fs::exists(af.partial_path()));
  EXPECT_THROW(af.file(), Error);
  EXPECT_THROW(r.write("y", std::vector<double>{3}), Error);  // commit() closed everything
  EXPECT_TRUE(fallens::h5::is_valid_hdf5(final_path));
  EXPECT_EQ(File::open_read(final_path).root().read_doubles("x"), (std::vector<double>{1, 2}));
  if (have_h5dump()) {
    EXPECT_EQ(std::system(("h5dump -H '" + final_path + "' >/dev/null").c_str()), 0);
  } else {
    std::cout << "h5dump not found: skipping the h5dump -H check\n";
  }
}

TEST_F(H5File, AtomicFileWithoutCommitLeavesNothing) {
  const std::string final_path = at("out.h5");
  std::string partial;
  {
    AtomicFile af(final_path);
    partial = af.partial_path();
    af.file().root().write("x", std::vector<double>{1, 2});
    EXPECT_TRUE(fs::exists(partial));
  }
  EXPECT_FALSE(fs::exists(final_path));
  EXPECT_FALSE(fs::exists(partial));
  // The same when the writer fails with an exception.
  try {
    AtomicFile af(final_path);
    Group r = af.file().root();
    r.write("x", std::vector<double>{1});
    r.write("x", std::vector<double>{1});  // exists: throws
    af.commit();
  } catch (const Error&) {
  }
  EXPECT_FALSE(fs::exists(final_path));
  EXPECT_FALSE(fs::exists(partial));
  EXPECT_TRUE(fs::is_empty(dir_));
}

TEST_F(H5File, AtomicFileCommitReplacesExistingFile) {
  const std::string final_path = at("out.h5");
  File::create(final_path).root().write("old", std::vector<double>{1});
  AtomicFile af(final_path);
  af.file().root().write("new", std::vector<double>{2});
  EXPECT_TRUE(File::open_read(final_path).root().has("old"));  // untouched until commit
  af.commit();
  const File f = File::open_read(final_path);
  EXPECT_FALSE(f.root().has("old"));
  EXPECT_TRUE(f.root().has("new"));
}

// What an ensemble calls before removing its checkpoints: it returns for a written file and
// names the file and the reason when there is none to flush.
TEST_F(H5File, MakeDurableFlushesAFileAndNamesAMissingOne) {
  {
    AtomicFile out(at("done.h5"));
    out.commit();
  }
  EXPECT_EQ(error_of([&] { fallens::h5::make_durable(at("done.h5")); }), "(no h5::Error thrown)");
  EXPECT_EQ(error_of([&] { fallens::h5::make_durable(at("gone.h5")); }),
            "cannot flush '" + at("gone.h5") + "' to the disk: No such file or directory");
}

TEST_F(H5File, RequireWritableNonexistentDirectory) {
  const std::string p = at("nope/out.h5");
  EXPECT_EQ(error_of([&] { fallens::h5::require_writable(p); }),
            "cannot write output '" + p + "': directory '" + at("nope") + "' does not exist");
  EXPECT_THROW(AtomicFile{p}, Error);
}

TEST_F(H5File, RequireWritableReadOnlyDirectory) {
  // Tests run as root, where permission bits do not block writes; procfs refuses new files.
  EXPECT_EQ(error_of([] { fallens::h5::require_writable("/proc/fallens-out.h5"); }),
            "cannot write output '/proc/fallens-out.h5': cannot create a file in directory '/proc' "
            "(No such file or directory)");
}

TEST_F(H5File, RequireWritableParentIsRegularFile) {
  std::ofstream(at("plain")) << "x";
  const std::string p = at("plain/out.h5");
  EXPECT_EQ(error_of([&] { fallens::h5::require_writable(p); }),
            "cannot write output '" + p + "': '" + at("plain") + "' is not a directory");
}

TEST_F(H5File, RequireWritableAcceptsWritableDirectoryAndLeavesNoProbe) {
  EXPECT_NO_THROW(fallens::h5::require_writable(at("out.h5")));
  EXPECT_TRUE(fs::is_empty(dir_));
}

// The output is renamed over an existing file: a pipe or device must not be swapped for it.
TEST_F(H5File, RequireWritableRefusesAPipe) {
  const std::string p = at("pipe.h5");
  ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
  EXPECT_EQ(error_of([&] { fallens::h5::require_writable(p); }),
            "cannot write output '" + p + "': it exists and is not a regular file");
  EXPECT_FALSE(fs::is_regular_file(p));
}

// A name that fits the file system but whose temporary "<name>.partial-<pid>" does not fails
// before the run, not when the finished run is written.
TEST_F(H5File, RequireWritableRefusesANameWhoseTemporaryIsTooLong) {
  const std::string p = at(std::string(245, 'n') + ".h5");  // 248 of the 255 a name may have
  { std::ofstream probe(p); ASSERT_TRUE(probe.good()) << "the name itself must fit"; }
  fs::remove(p);
  EXPECT_EQ(error_of([&] { fallens::h5::require_writable(p); }),
            "cannot write output '" + p + "': the name is too long for the file system (with the "
            "temporary suffix '.partial-<pid>')");
  EXPECT_TRUE(fs::is_empty(dir_));
}

// An immutable output (chattr +i) cannot be renamed over: refused before the run, not after.
TEST_F(H5File, RequireWritableRefusesAnImmutableExistingFile) {
  const std::string p = at("frozen.h5");
  std::ofstream(p) << "x";
  if (std::system(("chattr +i '" + p + "' 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "no chattr +i on this file system";
  const std::string message = error_of([&] { fallens::h5::require_writable(p); });
  std::system(("chattr -i '" + p + "'").c_str());
  EXPECT_EQ(message, "cannot write output '" + p + "': the existing file is not writable (Operation not permitted)");
}

TEST_F(H5File, RequireFreeSpaceNamesWhatIsNeededAndWhatIsFree) {
  EXPECT_NO_THROW(fallens::h5::require_free_space(at("out.h5"), 1));
  const std::string message = error_of([&] { fallens::h5::require_free_space(at("out.h5"), uintmax_t{1} << 62); });
  const std::string head = "cannot write output '" + at("out.h5") + "': it needs about 4611686018427.4 MB and '" +
                           dir_.string() + "' has ";
  EXPECT_EQ(message.substr(0, head.size()), head);
  EXPECT_EQ(message.substr(message.size() - 8), " MB free");
}

TEST_F(H5File, MissingDatasetErrorNamesDatasetAndFile) {
  const std::string path = at("x.h5");
  File::create(path).root().create_group("runs/000001");
  const File f = File::open_read(path);
  const Group run = f.root().open_group("runs/000001");
  // After the last ": " comes HDF5's own innermost error description (here HDF5 1.10).
  EXPECT_EQ(error_of([&] { run.read_doubles("h_top"); }),
            "h5: cannot open dataset '/runs/000001/h_top' in '" + path + "': object 'h_top' doesn't exist");
  EXPECT_EQ(error_of([&] { f.root().read_string("missing"); }),
            "h5: cannot open dataset '/missing' in '" + path + "': object 'missing' doesn't exist");
  const std::string absent = at("absent.h5");
  // HDF5's description of a failed system call (time stamp, flags, errno) is cut to the OS
  // reason.
  EXPECT_EQ(error_of([&] { File::open_read(absent); }),
            "h5: cannot open file '" + absent + "': No such file or directory");
  // A file that is something else, in the words the python tools use (HDF5 says "file
  // signature not found").
  const std::string text = at("notes.h5");
  std::ofstream(text) << "not HDF5\n";
  EXPECT_EQ(error_of([&] { File::open_read(text); }), "h5: cannot open file '" + text + "': not an HDF5 file");
}

TEST_F(H5File, WrongTypeOrRankThrows) {
  File f = File::create(at("t.h5"));
  Group r = f.root();
  r.write("i", std::vector<int64_t>{1, 2, 3});
  r.write("d", std::vector<double>{1, 2, 3});
  r.write_matrix("m", std::vector<double>{1, 2, 3, 4}, 2, 2);
  r.write_string("s", "text");
  r.create_group("runs");
  const std::string in = "' in '" + at("t.h5") + "': ";
  EXPECT_EQ(error_of([&] { r.read_doubles("i"); }),
            "h5: cannot read dataset '/i" + in + "stored type is int64, expected floating point");
  EXPECT_EQ(error_of([&] { r.read_int64s("d"); }),
            "h5: cannot read dataset '/d" + in + "stored type is float64, expected an integer that fits int64");
  EXPECT_EQ(error_of([&] { r.read_doubles("m"); }),
            "h5: cannot read dataset '/m" + in + "stored rank is 2, expected 1");
  EXPECT_EQ(error_of([&] { r.read_matrix("d"); }),
            "h5: cannot read dataset '/d" + in + "stored rank is 1, expected 2");
  EXPECT_EQ(error_of([&] { r.read_doubles("s"); }),
            "h5: cannot read dataset '/s" + in + "stored type is string, expected floating point");
  EXPECT_EQ(error_of([&] { r.read_string("d"); }),
            "h5: cannot read dataset '/d" + in + "stored type is float64, expected a string");
  // A group is not a dataset. This reason and 'name already exists' below are HDF5's own words.
  EXPECT_EQ(error_of([&] { r.read_doubles("runs"); }), "h5: cannot open dataset '/runs" + in + "not a dataset");
  // Writes that cannot be represented faithfully are refused too.
  EXPECT_EQ(error_of([&] { r.write("d", std::vector<double>{9}); }),  // exists: no silent replace
            "h5: cannot create dataset '/d" + in + "name already exists");
  EXPECT_EQ(error_of([&] { r.write_matrix("m2", std::vector<double>{1, 2, 3}, 2, 2); }),
            "h5: cannot write dataset '/m2" + in + "3 values for a 2x2 matrix");
  EXPECT_EQ(error_of([&] { r.write_string("nul", std::string("a\0b", 3)); }),
            "h5: cannot write dataset '/nul" + in + "string contains a NUL byte");
  // An empty handle has neither a path nor a file to name.
  EXPECT_EQ(error_of([] { Group{}.read_doubles("x"); }), "h5: cannot open dataset 'x' in '': invalid location ID");
}

TEST_F(H5File, WritesToReadOnlyFileThrow) {
  File::create(at("ro.h5")).close();
  {
    const File f = File::open_read(at("ro.h5"));
    Group r = f.root();
    EXPECT_EQ(error_of([&] { r.write("x", std::vector<double>{1}); }),
              "h5: cannot create dataset '/x' in '" + at("ro.h5") + "': no write intent on file");
  }  // the file stays open (read-only) while any Group of it is alive
  File::open_rw(at("ro.h5")).root().write("x", std::vector<double>{1});
  EXPECT_EQ(File::open_read(at("ro.h5")).root().read_doubles("x"), (std::vector<double>{1}));
}

TEST_F(H5File, IsValidHdf5) {
  File::create(at("ok.h5")).root().write("x", std::vector<double>(1000, 1.0));
  EXPECT_TRUE(fallens::h5::is_valid_hdf5(at("ok.h5")));
  EXPECT_FALSE(fallens::h5::is_valid_hdf5(at("absent.h5")));
  std::ofstream(at("text.h5")) << "not hdf5\n";
  EXPECT_FALSE(fallens::h5::is_valid_hdf5(at("text.h5")));
  fs::copy_file(at("ok.h5"), at("cut.h5"));
  fs::resize_file(at("cut.h5"), fs::file_size(at("ok.h5")) / 2);  // a killed writer's leftovers
  EXPECT_FALSE(fallens::h5::is_valid_hdf5(at("cut.h5")));
}

TEST_F(H5File, FailuresPrintNothing) {
  std::ofstream(at("text.h5")) << "not hdf5\n";
  ::testing::internal::CaptureStderr();
  EXPECT_THROW(File::open_read(at("text.h5")), Error);
  EXPECT_FALSE(fallens::h5::is_valid_hdf5(at("text.h5")));
  {
    File f = File::create(at("x.h5"));
    EXPECT_THROW(f.root().read_doubles("nope"), Error);
    EXPECT_THROW(f.root().open_group("a/b"), Error);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST_F(H5File, InMemoryImageRoundTripsAndIsAValidFile) {
  std::vector<unsigned char> bytes;
  {
    fallens::h5::File mem = fallens::h5::File::create_in_memory("run-image");
    fallens::h5::Group g = mem.root().create_group("runs/000007");
    const std::vector<double> v{1.5, -2.0, 3.25};
    g.write("h_top", std::span<const double>(v));
    g.set_attr("status", "ok");
    bytes = mem.image();
  }
  ASSERT_GT(bytes.size(), 0u);
  {
    fallens::h5::File back = fallens::h5::File::open_image(bytes, "run-image");
    const fallens::h5::Group g = back.root().open_group("runs/000007");
    EXPECT_EQ(g.read_doubles("h_top"), (std::vector<double>{1.5, -2.0, 3.25}));
    EXPECT_EQ(g.attr_string("status"), "ok");
  }
  // The bytes are a complete HDF5 file: written verbatim they open as one.
  const std::string path = at("image.h5");
  FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  EXPECT_TRUE(fallens::h5::is_valid_hdf5(path));
}

// Files are written in the HDF5 1.8 format, whose object headers carry checksums: a header
// damaged on disk is refused with an error that says so. (In the default 1.6 format there is no
// checksum to check, and HDF5 1.10 read such damage as data or crashed on it.)
TEST_F(H5File, ADamagedObjectHeaderIsRefusedByItsChecksum) {
  {
    File f = File::create(at("ok.h5"));
    f.root().set_attr("steps", int64_t{42});
    f.root().write("x", std::vector<double>(10, 1.0));
  }
  std::ifstream in(at("ok.h5"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t header = bytes.find("OHDR");
  ASSERT_NE(header, std::string::npos) << "no version-2 object header: the file has no checksums";
  EXPECT_EQ(File::open_read(at("ok.h5")).root().attr_int("steps"), 42);
  bytes[header + 20] = static_cast<char>(bytes[header + 20] ^ 0x5a);
  std::ofstream(at("bad.h5"), std::ios::binary) << bytes;
  const std::string error = error_of([&] { (void)File::open_read(at("bad.h5")).root().attr_int("steps"); });
  EXPECT_NE(error.find("checksum"), std::string::npos) << error;
}
