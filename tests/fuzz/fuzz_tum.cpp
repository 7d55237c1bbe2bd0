// TUM RGB-D folders (clouds/tum.h): rgb.txt and depth.txt read and associated
// as TumFolderSource does before its first frame. One input holds both lists,
// rgb.txt first, split at a line "#depth.txt" (fuzz_util.h splitParts).
#include "fuzz_util.h"
#include "vsgrasp/clouds/tum.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = vsgrasp::fuzz::splitParts(vsgrasp::fuzz::bytesOf(data, size), "\n#depth.txt\n", 2);
  const std::string rgb = vsgrasp::fuzz::writeScratch("tum/rgb.txt", parts[0]);
  const std::string depth = vsgrasp::fuzz::writeScratch("tum/depth.txt", parts.size() > 1 ? parts[1] : parts[0]);
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] {
    vsgrasp::TumFolderSource src((vsgrasp::fuzz::scratchDir() / "tum").string());
    (void)src.size();
    (void)src.describe();
  });
  return 0;
}
