#include "fallens/file_seal.hpp"

#include <sys/types.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace fallens {

namespace {

// CRC-32 of the file's first `length` bytes, read in blocks; false if the read fails.
bool crc32_of_prefix(std::FILE* f, uintmax_t length, uint32_t& crc) {
  std::vector<unsigned char> block(1 << 20);
  crc = 0;
  if (::fseeko(f, 0, SEEK_SET) != 0) return false;
  while (length > 0) {
    const size_t want = static_cast<size_t>(std::min<uintmax_t>(length, block.size()));
    if (std::fread(block.data(), 1, want, f) != want) return false;
    crc = crc32_of({block.data(), want}, crc);
    length -= want;
  }
  return true;
}

using FilePtr = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

std::string seal_text(uint32_t crc) {
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08x", crc);
  return std::string(kSealTag) + hex + "\n";
}

}  // namespace

uint32_t crc32_of(std::span<const unsigned char> bytes, uint32_t crc) {
  // zlib takes lengths as uInt: feed it in pieces that fit.
  while (!bytes.empty()) {
    const size_t n = std::min<size_t>(bytes.size(), std::numeric_limits<uInt>::max());
    crc = static_cast<uint32_t>(::crc32(crc, bytes.data(), static_cast<uInt>(n)));
    bytes = bytes.subspan(n);
  }
  return crc;
}

std::string seal_for(std::span<const unsigned char> contents) { return seal_text(crc32_of(contents)); }

SealState check_seal(const std::string& path) {
  FilePtr f(std::fopen(path.c_str(), "rb"), std::fclose);
  if (!f || ::fseeko(f.get(), 0, SEEK_END) != 0) return SealState::unreadable;
  const off_t end = ::ftello(f.get());
  if (end < 0) return SealState::unreadable;
  const auto size = static_cast<uintmax_t>(end);
  if (size < kSealSize) return SealState::unsealed;
  std::array<char, kSealSize> tail{};
  if (::fseeko(f.get(), static_cast<off_t>(size - kSealSize), SEEK_SET) != 0 ||
      std::fread(tail.data(), 1, tail.size(), f.get()) != tail.size())
    return SealState::unreadable;
  const std::string_view text(tail.data(), tail.size());
  if (!text.starts_with(kSealTag) || text.back() != '\n') return SealState::unsealed;
  uint32_t crc = 0;
  if (!crc32_of_prefix(f.get(), size - kSealSize, crc)) return SealState::unreadable;
  return text == seal_text(crc) ? SealState::intact : SealState::broken;
}

void append_seal(const std::string& path) {
  // errno after a short read or write may be stale (a short fread need not set it): the reason
  // is the OS's only when the stream says it failed.
  const auto fail = [&](std::FILE* f, const char* what) {
    const int err = errno;
    throw std::runtime_error("cannot seal '" + path + "': " +
                             (f == nullptr || std::ferror(f) ? std::generic_category().message(err) : what));
  };
  errno = 0;
  FilePtr f(std::fopen(path.c_str(), "r+b"), std::fclose);
  if (!f) fail(nullptr, "");
  if (::fseeko(f.get(), 0, SEEK_END) != 0) fail(f.get(), "cannot seek");
  const off_t end = ::ftello(f.get());
  uint32_t crc = 0;
  if (end < 0 || !crc32_of_prefix(f.get(), static_cast<uintmax_t>(end), crc))
    fail(f.get(), "the file changed while it was read");
  const std::string seal = seal_text(crc);
  // Switching from reading to writing needs a seek in between (C17 7.21.5.3).
  if (::fseeko(f.get(), 0, SEEK_END) != 0 ||
      std::fwrite(seal.data(), 1, seal.size(), f.get()) != seal.size())
    fail(f.get(), "write failed");
  std::FILE* raw = f.release();
  if (std::fclose(raw) != 0) fail(nullptr, "");
}

}  // namespace fallens
