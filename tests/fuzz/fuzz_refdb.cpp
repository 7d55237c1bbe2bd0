// The reference database file (perception/reference_database.h), as `vsgrasp
// detect --db` and the grasp task load it. The file ends in an FNV-1a checksum
// of its payload; the target puts the right one on every input, so that mutated
// payloads reach the parser instead of stopping at the checksum (the checksum
// test itself is tests/perception/test_database.cpp's).
#include <cstring>

#include "fuzz_util.h"
#include "vsgrasp/perception/reference_database.h"

namespace {

std::uint64_t fnv1a(std::string_view bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string file(vsgrasp::fuzz::bytesOf(data, size));
  constexpr std::size_t kHead = 8 + 4;                     // magic, version
  if (file.size() >= kHead + 8 && (data[size - 1] & 1)) {  // half the inputs keep the checksum they have
    const std::uint64_t sum = fnv1a(std::string_view(file).substr(kHead, file.size() - kHead - 8));
    std::memcpy(&file[file.size() - 8], &sum, 8);
  }
  const std::string path = vsgrasp::fuzz::writeScratch("db.bin", file);
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] { vsgrasp::ReferenceDatabase::load(path); });
  return 0;
}
