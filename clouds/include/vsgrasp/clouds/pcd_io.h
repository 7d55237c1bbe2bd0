#pragma once
// Reading and writing organised PCD files.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vsgrasp/clouds/organise.h"
#include "vsgrasp/clouds/organized_cloud.h"

namespace vsgrasp {

struct PcdContents {
  Cloud::Ptr cloud;
  // Per-point labels when the file has a `label` field (e.g. mOSD ground
  // truth); empty otherwise.
  std::vector<std::uint32_t> labels;
  std::vector<std::string> fields;  // field names as stored in the file
  // Set when an unorganised file was re-projected onto a pixel grid.
  std::optional<OrganiseStats> organised;
};

// Reads a PCD file (ascii, binary or binary_compressed, as PCL writes them).
// Throws vsgrasp::Error naming the file, and the header field or data line at
// fault, when it is missing, truncated or corrupt, when its header numbers
// (WIDTH, HEIGHT, POINTS, SIZE, TYPE, COUNT) disagree with each other or with
// the data, or when x, y, z (float32), rgb/rgba or label have an unusable type.
// The header is checked before any allocation sized by it.
PcdContents readPcd(const std::string& path);
// As readPcd, from the bytes of a PCD file; `name` stands for the file in errors.
PcdContents parsePcd(std::string_view bytes, const std::string& name);

// As readPcd, and requires an organised cloud. An unorganised file (the valid
// points of a pinhole frame, W x 1) is re-projected with `organise` when given
// (labels follow their points; empty pixels get label 0), else rejected with
// an error that says how to organise it.
PcdContents readOrganizedPcd(const std::string& path, const std::optional<PinholeIntrinsics>& organise = std::nullopt);

// Writes binary_compressed PCD atomically (temporary file + rename): on
// failure the destination is left untouched. Throws vsgrasp::Error.
void writePcd(const std::string& path, const Cloud& cloud);

}  // namespace vsgrasp
