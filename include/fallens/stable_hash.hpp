#pragma once
// A 64-bit hash whose value is fixed by its definition (FNV-1a), not by the compiler or the
// standard library: std::hash differs between libstdc++ and libc++, so a fingerprint built on it
// made a Clang build refuse a GCC build's checkpoints of the very same ensemble.
#include <cstdint>
#include <string_view>

namespace fallens {

// FNV-1a, 64 bits (offset basis 14695981039346656037, prime 1099511628211).
[[nodiscard]] constexpr uint64_t stable_hash64(std::string_view bytes) {
  uint64_t h = 14695981039346656037ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace fallens
