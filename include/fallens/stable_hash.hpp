#pragma once
// A 64-bit hash whose value is fixed by its definition (FNV-1a), not by the compiler or the
// standard library: std::hash differs between libstdc++ and libc++, so a fingerprint built on it
// made a Clang build refuse a GCC build's checkpoints of the very same ensemble.
#include <cstdint>
#include <string_view>

namespace fallens {

inline constexpr uint64_t kStableHashStart = 14695981039346656037ULL;  // FNV-1a's offset basis

// FNV-1a, 64 bits (prime 1099511628211). It runs byte by byte, so a text given in pieces hashes
// as the whole: stable_hash64(b, stable_hash64(a)) == stable_hash64(a + b).
[[nodiscard]] constexpr uint64_t stable_hash64(std::string_view bytes, uint64_t h = kStableHashStart) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace fallens
