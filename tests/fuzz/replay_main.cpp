// Runs a fuzz target's LLVMFuzzerTestOneInput on files, as libFuzzer does when
// given files instead of a corpus to grow: the normal (g++) build replays every
// target on its seed corpus and on the inputs of past findings (ctest
// fuzz.replay.NAME), without clang or libFuzzer. An input that crashes fails
// the test by crashing it; one that takes over --max-seconds (1) fails it too.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);  // optional, as in libFuzzer

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (LLVMFuzzerInitialize) LLVMFuzzerInitialize(&argc, &argv);
  double max_s = 1.0;
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--max-seconds") == 0 && i + 1 < argc) {
      max_s = std::atof(argv[++i]);
      continue;
    }
    const fs::path p(argv[i]);
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file() && e.path().filename().string()[0] != '.') files.push_back(e.path());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else if (!fs::exists(p)) {
      continue;  // a target without findings has no regressions folder
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "replay: no input files\n");
    return 2;
  }
  int slow = 0;
  double worst = 0;
  for (const fs::path& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const auto t0 = std::chrono::steady_clock::now();
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    worst = std::max(worst, s);
    if (s > max_s) {
      std::fprintf(stderr, "replay: %s took %.2f s (over %.2f s)\n", f.string().c_str(), s, max_s);
      ++slow;
    }
  }
  std::printf("replay: %zu inputs, slowest %.3f s, %d over %.2f s\n", files.size(), worst, slow, max_s);
  return slow > 0 ? 1 : 0;
}
