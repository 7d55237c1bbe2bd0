#pragma once
// Re-projects an unorganised cloud onto its pinhole camera's pixel grid.
//
// Some datasets store only the valid points of a camera frame as a W x 1 list
// (e.g. mOSD-style frames saved unorganised). Every point (x, y, z) of the
// optical frame goes to pixel u = round(fx x / z + cx), v = round(fy y / z + cy);
// the points keep their xyz and colour. When several points fall on one pixel
// the nearest (smallest z) stays, as a depth camera would have seen it. Points
// with NaN/infinite coordinates or z <= 0, or that project outside the image,
// are dropped and counted. Pixels no point reaches are NaN with black colour.
#include <string>
#include <vector>

#include "vsgrasp/clouds/organized_cloud.h"

namespace vsgrasp {

struct OrganiseStats {
  std::size_t input = 0;            // points read
  std::size_t placed = 0;           // pixels that received a point
  std::size_t collisions = 0;       // points that lost their pixel to a nearer one
  std::size_t dropped_invalid = 0;  // NaN/infinite coordinates or z <= 0
  std::size_t dropped_outside = 0;  // projected outside the image
  std::size_t dropped() const { return collisions + dropped_invalid + dropped_outside; }
};

struct OrganisedCloud {
  Cloud::Ptr cloud;               // k.width x k.height, row-major pixels
  std::vector<int> source_index;  // per pixel: the input point it holds, or -1
  OrganiseStats stats;
};

// Throws vsgrasp::Error naming `what` when the intrinsics are unusable.
OrganisedCloud organiseCloud(const Cloud& cloud, const PinholeIntrinsics& k, const std::string& what = "cloud");

// "fx,fy,cx,cy,W,H" (px) or "kinect" (Kinect v1: 525,525,319.5,239.5,640,480).
// Throws vsgrasp::Error naming `what` (e.g. the CLI flag) and the value when
// the count is wrong, a field is not a number, a focal length is not
// positive, or W, H are not integers in [1, 16384].
PinholeIntrinsics parsePinholeSpec(const std::string& spec, const std::string& what = "--organise");

// One line: "N points -> WxH: P pixels, C collisions (nearest kept), D dropped (...)".
std::string describe(const OrganiseStats& s, const PinholeIntrinsics& k);

}  // namespace vsgrasp
