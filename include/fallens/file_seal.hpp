#pragma once
// The seal: a short text trailer fallens appends to every HDF5 file it writes (run files,
// ensemble files, merges, checkpoints), holding the CRC-32 of all the bytes before it. HDF5
// checksums its metadata in the 1.8 format but not its data, nor the global heap of
// variable-length strings, where a damaged byte crashed HDF5 1.10.8; the seal covers every
// byte, so a file damaged after fallens wrote it is refused before HDF5 reads any of it.
//
// HDF5 ignores bytes past the end of its own data, so programs built on it (h5py, h5dump) read a
// sealed file as any other. A program that opens the file for writing (h5py's "r+" or "a") cuts
// them off when it closes it: a file changed since fallens wrote it is unsealed, not broken.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace fallens {

// "\nfallens-seal crc32 xxxxxxxx\n", the CRC-32 (zlib's, as in gzip and PNG) in lower-case hex.
inline constexpr std::string_view kSealTag = "\nfallens-seal crc32 ";
inline constexpr size_t kSealSize = kSealTag.size() + 9;

// Why a file with a broken seal is refused, as the messages say it.
inline constexpr std::string_view kBrokenSealReason =
    "its bytes no longer match the CRC-32 seal fallens wrote at its end";

uint32_t crc32_of(std::span<const unsigned char> bytes, uint32_t crc = 0);
std::string seal_for(std::span<const unsigned char> contents);  // the trailer for these bytes

enum class SealState {
  intact,    // ends with a seal whose CRC matches the bytes before it
  unsealed,  // no seal at the end (written by another program or changed since)
  broken,    // a seal whose CRC does not match: damaged after fallens wrote it
  unreadable,
};
SealState check_seal(const std::string& path);

// Appends the seal of the file's current contents. Throws std::runtime_error naming the path
// and the reason (a full disk) if it cannot.
void append_seal(const std::string& path);

}  // namespace fallens
