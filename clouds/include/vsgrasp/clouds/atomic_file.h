#pragma once
// Writing files so that nothing is ever half-written: the content goes to a
// temporary file beside the destination, which is then renamed over it. On
// failure the temporary is removed and the destination left as it was.
#include <functional>
#include <string>

namespace vsgrasp {

// `write` writes the file at the path it is given (a temporary that keeps the
// destination's extension, for writers that choose the format from it) and
// returns false on failure. Throws vsgrasp::Error naming `path`.
void writeViaTemporary(const std::string& path, const std::function<bool(const std::string& tmp)>& write);

// Writes `bytes` to `path` atomically. Throws vsgrasp::Error naming `path`.
void writeFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace vsgrasp
