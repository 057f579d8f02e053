// The seal fallens appends to its files (file_seal.hpp), and how the HDF5 wrapper uses it:
// AtomicFile seals what it commits, File::open_read refuses a broken seal before HDF5 reads.
#include "fallens/file_seal.hpp"
#include "fallens/h5_file.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using fallens::SealState;
using namespace std::string_literals;

namespace {

class FileSeal : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "fallens-seal-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string at(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::string contents_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

std::span<const unsigned char> bytes_of(const std::string& s) {
  return {reinterpret_cast<const unsigned char*>(s.data()), s.size()};
}

// A committed run-like file: what fallens writes.
void write_sealed_h5(const std::string& path) {
  fallens::h5::AtomicFile out(path);
  fallens::h5::Group run = out.file().root().create_group("run");
  run.set_attr("status", "ok");
  run.write("h_top", std::vector<double>(200, 0.25));
  out.commit();
}

std::string open_error(const std::string& path) {
  try {
    (void)fallens::h5::File::open_read(path).root().open_group("run").read_doubles("h_top");
  } catch (const fallens::h5::Error& e) {
    return e.what();
  }
  return "(opened)";
}

}  // namespace

// The standard CRC-32 check value (ISO-HDLC, as zlib, gzip and PNG compute it).
TEST_F(FileSeal, Crc32OfTheCheckStringIsTheStandardValue) {
  EXPECT_EQ(fallens::crc32_of(bytes_of("123456789")), 0xcbf43926u);
  EXPECT_EQ(fallens::crc32_of(bytes_of("")), 0u);
  // Fed in pieces, the same CRC.
  EXPECT_EQ(fallens::crc32_of(bytes_of("56789"), fallens::crc32_of(bytes_of("1234"))), 0xcbf43926u);
  EXPECT_EQ(fallens::seal_for(bytes_of("123456789")), "\nfallens-seal crc32 cbf43926\n");
  EXPECT_EQ(fallens::seal_for(bytes_of("")).size(), fallens::kSealSize);
}

TEST_F(FileSeal, AppendedSealIsIntactUntilAByteChanges) {
  const std::string body = "some bytes\0 of a file"s;
  write_file(at("f"), body);
  EXPECT_EQ(fallens::check_seal(at("f")), SealState::unsealed);
  fallens::append_seal(at("f"));
  EXPECT_EQ(contents_of(at("f")), body + fallens::seal_for(bytes_of(body)));
  EXPECT_EQ(fallens::check_seal(at("f")), SealState::intact);
  for (size_t i : {size_t{0}, size_t{10}, body.size() - 1}) {  // the first, a middle, the last byte
    std::string damaged = contents_of(at("f"));
    damaged[i] = static_cast<char>(damaged[i] ^ 0x01);
    write_file(at("g"), damaged);
    EXPECT_EQ(fallens::check_seal(at("g")), SealState::broken) << "byte " << i;
  }
  std::string bad_hex = contents_of(at("f"));
  bad_hex[bad_hex.size() - 2] = bad_hex[bad_hex.size() - 2] == '0' ? '1' : '0';
  write_file(at("h"), bad_hex);
  EXPECT_EQ(fallens::check_seal(at("h")), SealState::broken);
  EXPECT_EQ(fallens::check_seal(at("missing")), SealState::unreadable);
  write_file(at("tiny"), "x");
  EXPECT_EQ(fallens::check_seal(at("tiny")), SealState::unsealed);
}

TEST_F(FileSeal, AppendingToAMissingFileNamesIt) {
  try {
    fallens::append_seal(at("missing"));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot seal '" + at("missing") + "': No such file or directory");
  }
}

// What AtomicFile commits is sealed, and HDF5 reads it with the seal at its end.
TEST_F(FileSeal, CommittedFilesAreSealedAndReadable) {
  write_sealed_h5(at("run.h5"));
  EXPECT_EQ(fallens::check_seal(at("run.h5")), SealState::intact);
  EXPECT_EQ(open_error(at("run.h5")), "(opened)");
  EXPECT_TRUE(fallens::h5::is_valid_hdf5(at("run.h5")));
}

// A byte of data damaged: HDF5 has no checksum there and would read the wrong number; the seal
// refuses the file, naming it and why.
TEST_F(FileSeal, ADamagedDataByteIsRefusedByTheSeal) {
  write_sealed_h5(at("run.h5"));
  std::string bytes = contents_of(at("run.h5"));
  const double v = 0.25;
  const std::string pattern(reinterpret_cast<const char*>(&v), sizeof v);
  const size_t at_data = bytes.find(pattern);
  ASSERT_NE(at_data, std::string::npos);
  bytes[at_data + 7] = static_cast<char>(bytes[at_data + 7] ^ 0x40);  // the exponent's top bit
  write_file(at("bad.h5"), bytes);
  EXPECT_EQ(open_error(at("bad.h5")),
            "h5: cannot open file '" + at("bad.h5") +
                "': damaged: its bytes no longer match the CRC-32 seal fallens wrote at its end");
  // Without the seal the same damage reads as a wrong value: this is what the seal catches.
  bytes.resize(bytes.size() - fallens::kSealSize);
  write_file(at("unsealed.h5"), bytes);
  const auto h = fallens::h5::File::open_read(at("unsealed.h5")).root().open_group("run").read_doubles("h_top");
  EXPECT_NE(h[0], 0.25);
}

// The check is made once per file, but a file changed in place since is checked again.
TEST_F(FileSeal, AFileDamagedAfterItWasCheckedIsCheckedAgain) {
  write_sealed_h5(at("run.h5"));
  EXPECT_EQ(open_error(at("run.h5")), "(opened)");
  std::string bytes = contents_of(at("run.h5"));
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x10);
  // Past a coarse ctime's tick (4 ms at HZ = 250 on kernels before 6.13), which the check needs.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  write_file(at("run.h5"), bytes);  // same inode and size
  EXPECT_NE(open_error(at("run.h5")).find("damaged: its bytes no longer match"), std::string::npos);
}
