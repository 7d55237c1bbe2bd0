#pragma once
// Heavy, rarely used libraries live in MODULE libraries loaded on first use:
// at start-up the dynamic loader resolves every symbol of every linked library
// (Debian builds them BIND_NOW), and OpenCV's image codecs alone pull in GDAL
// and ~120 libraries, which costs a short command more than its work.
//
// A module exports `extern "C" const void* ENTRY()` returning a static table
// of function pointers (the Api struct both sides include). Modules are looked
// for in $VSGRASP_MODULE_DIR if set, next to the running executable
// (build/bin), then in ../lib/vsgrasp/ of it (an installed layout); no source
// paths are compiled in.
#include <filesystem>
#include <string>

namespace vsgrasp {

// The folder of the running executable (/proc/self/exe). Throws vsgrasp::Error
// when it cannot be read.
std::filesystem::path executableDir();

// Loads `file_name` once per process and returns what its `entry` returns.
// Throws vsgrasp::Error naming the module file (and dlerror()) when it is
// missing, cannot be loaded or lacks the entry point.
const void* loadModule(const std::string& file_name, const char* entry);

template <class Api>
const Api& moduleApi(const std::string& file_name, const char* entry) {
  return *static_cast<const Api*>(loadModule(file_name, entry));
}

}  // namespace vsgrasp
