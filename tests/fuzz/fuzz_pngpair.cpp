// PNG pair folders (clouds/image_io.h readPngPair): camera_info.yaml,
// depth.png (16-bit mm) and color.png. One input holds the three files in that
// order, split at the line "--vsgrasp-part--" (fuzz_util.h splitParts); a
// missing color.png is allowed, as in the reader.
#include <filesystem>

#include "fuzz_util.h"
#include "vsgrasp/clouds/image_io.h"

// The image codecs module (OpenCV's imgcodecs, ~120 libraries) is dlopen'ed at
// the first image read: over 1 s, which libFuzzer would call a hang. Load it first.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::string p = vsgrasp::fuzz::writeScratch("preload.png", "not a png");
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] { vsgrasp::readImageFile(p); });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = vsgrasp::fuzz::splitParts(vsgrasp::fuzz::bytesOf(data, size), "\n--vsgrasp-part--\n", 3);
  vsgrasp::fuzz::writeScratch("pair/camera_info.yaml", parts[0]);
  vsgrasp::fuzz::writeScratch("pair/depth.png", parts.size() > 1 ? parts[1] : std::string_view());
  const auto color = vsgrasp::fuzz::scratchDir() / "pair/color.png";
  std::error_code ec;
  if (parts.size() > 2)
    vsgrasp::fuzz::writeScratch("pair/color.png", parts[2]);
  else
    std::filesystem::remove(color, ec);
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] {
    const vsgrasp::RgbdFrame f = vsgrasp::readPngPair((vsgrasp::fuzz::scratchDir() / "pair").string());
    vsgrasp::validateFrame(f, "fuzz pair");
  });
  return 0;
}
