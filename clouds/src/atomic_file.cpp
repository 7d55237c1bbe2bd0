#include "vsgrasp/clouds/atomic_file.h"

#include <filesystem>
#include <fstream>

#include "vsgrasp/clouds/error.h"

namespace fs = std::filesystem;

namespace vsgrasp {

void writeViaTemporary(const std::string& path, const std::function<bool(const std::string&)>& write) {
  const fs::path dest(path);
  std::error_code ec;
  if (dest.has_parent_path() && !fs::is_directory(dest.parent_path(), ec))
    throw Error(path + ": folder " + dest.parent_path().string() + " does not exist");
  const fs::path tmp = dest.parent_path() / (".tmp-" + dest.filename().string());
  bool ok = false;
  try {
    ok = write(tmp.string());
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  if (!ok) {
    fs::remove(tmp, ec);
    throw Error(path + ": cannot write");
  }
  fs::rename(tmp, dest, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(path + ": cannot move the written file into place: " + ec.message());
  }
}

void writeFileAtomically(const std::string& path, const std::string& bytes) {
  writeViaTemporary(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    return bool(out.flush());
  });
}

}  // namespace vsgrasp
