#pragma once
// FNV-1a, 64 bits: a hash stable across runs, compilers and machines
// (std::hash is not guaranteed to be), for file checksums, cache keys and seeds.
// `h` continues a hash over several pieces.
#include <cstdint>
#include <string>

namespace vsgrasp {

constexpr std::uint64_t kFnv1aOffset = 1469598103934665603ull;

inline std::uint64_t fnv1a(const std::string& bytes, std::uint64_t h = kFnv1aOffset) {
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace vsgrasp
