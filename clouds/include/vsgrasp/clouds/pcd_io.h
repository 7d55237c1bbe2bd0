#pragma once
// Reading and writing organised PCD files.
#include <cstdint>
#include <string>
#include <vector>

#include "vsgrasp/clouds/organized_cloud.h"

namespace vsgrasp {

struct PcdContents {
  Cloud::Ptr cloud;
  // Per-point labels when the file has a `label` field (e.g. mOSD ground
  // truth); empty otherwise.
  std::vector<std::uint32_t> labels;
  std::vector<std::string> fields;  // field names as stored in the file
};

// Reads a PCD file (any PCL encoding). Throws vsgrasp::Error naming the file
// when it is missing, truncated, corrupt, or lacks x, y, z.
PcdContents readPcd(const std::string& path);

// As readPcd, and requires an organised cloud.
PcdContents readOrganizedPcd(const std::string& path);

// Writes binary_compressed PCD atomically (temporary file + rename): on
// failure the destination is left untouched. Throws vsgrasp::Error.
void writePcd(const std::string& path, const Cloud& cloud);

}  // namespace vsgrasp
