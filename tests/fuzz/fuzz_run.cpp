// Grasp run folders (grasp/run_record.h loadRunRecord, as vsgrasp-viewer reads
// them): run.json, result.json and run_log.jsonl from one input, in that
// order, split at the line "--vsgrasp-part--". The key images and clouds the
// manifest may name are tests/grasp/data/run_v1's, copied beside them once.
#include <filesystem>

#include "fuzz_util.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/grasp/run_record.h"

namespace fs = std::filesystem;

// The image codecs module (OpenCV's imgcodecs, ~120 libraries) is dlopen'ed at
// the first image read: over 1 s, which libFuzzer would call a hang. Load it first.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::string p = vsgrasp::fuzz::writeScratch("preload.png", "not a png");
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] { vsgrasp::readImageFile(p); });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fs::path dir = [] {
    const fs::path d = vsgrasp::fuzz::scratchDir() / "run";
    fs::create_directories(d);
    for (const auto& e : fs::directory_iterator(fs::path(VSGRASP_TEST_SOURCE_DIR) / "grasp/data/run_v1"))
      if (e.path().extension() == ".png" || e.path().extension() == ".pcd")
        fs::copy_file(e.path(), d / e.path().filename(), fs::copy_options::overwrite_existing);
    return d;
  }();
  const auto parts = vsgrasp::fuzz::splitParts(vsgrasp::fuzz::bytesOf(data, size), "\n--vsgrasp-part--\n", 3);
  const char* names[] = {"run/run.json", "run/result.json", "run/run_log.jsonl"};
  for (std::size_t i = 0; i < 3; ++i)
    vsgrasp::fuzz::writeScratch(names[i], i < parts.size() ? parts[i] : std::string_view());
  vsgrasp::fuzz::expectOnlyVsgraspErrors([&] { vsgrasp::loadRunRecord(dir.string()); });
  return 0;
}
