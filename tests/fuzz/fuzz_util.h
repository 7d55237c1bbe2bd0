#pragma once
// Shared by the fuzz targets (tests/fuzz/fuzz_*.cpp, issue 18).
//
// A reader of outside data may refuse its input only with vsgrasp::Error (the
// command-line tools print it and exit 1). Anything else escaping it, say
// std::bad_alloc, a nlohmann or YAML exception, cv::Exception, is a finding:
// the target aborts, and libFuzzer saves the input as a crash.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp::fuzz {

inline std::string_view bytesOf(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs a reader on one input: vsgrasp::Error is an answer, any other exception a finding.
template <typename F>
void expectOnlyVsgraspErrors(F&& f) {
  try {
    f();
  } catch (const vsgrasp::Error&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: not a vsgrasp::Error: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz: an exception of unknown type\n");
    std::abort();
  }
}

// A private folder of this process (under TMPDIR), made once and removed at exit;
// readers that take a path read the input from a file in it.
inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path d =
        std::filesystem::path(tmp && *tmp ? tmp : "/tmp") / ("vsgrasp-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    static struct Remove {
      std::filesystem::path d;
      ~Remove() {
        std::error_code ec;
        std::filesystem::remove_all(d, ec);
      }
    } remove{d};
    return d;
  }();
  return dir;
}

// Writes `bytes` to scratchDir()/name (replacing it) and returns the path.
inline std::string writeScratch(const std::string& name, std::string_view bytes) {
  const std::filesystem::path p = scratchDir() / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
  return p.string();
}

// Splits an input into parts at each occurrence of `separator` (for readers of
// several files: a folder's files from one input).
inline std::vector<std::string_view> splitParts(std::string_view in, std::string_view separator,
                                                std::size_t max_parts) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_parts) {
    const std::size_t at = in.find(separator);
    if (at == std::string_view::npos) break;
    parts.push_back(in.substr(0, at));
    in.remove_prefix(at + separator.size());
  }
  parts.push_back(in);
  return parts;
}

}  // namespace vsgrasp::fuzz
