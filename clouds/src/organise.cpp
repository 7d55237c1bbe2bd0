#include "vsgrasp/clouds/organise.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

OrganisedCloud organiseCloud(const Cloud& in, const PinholeIntrinsics& k, const std::string& what) {
  validateIntrinsics(k, what);
  OrganisedCloud out;
  const std::size_t n = std::size_t(k.width) * std::size_t(k.height);
  out.cloud = std::make_shared<Cloud>(k.width, k.height);
  out.cloud->is_dense = false;
  out.cloud->header = in.header;
  out.cloud->sensor_origin_ = in.sensor_origin_;
  out.cloud->sensor_orientation_ = in.sensor_orientation_;
  out.source_index.assign(n, -1);
  OrganiseStats& s = out.stats;
  s.input = in.size();
  for (std::size_t i = 0; i < in.size(); ++i) {
    const PointT& p = in[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || p.z <= 0.f) {
      ++s.dropped_invalid;
      continue;
    }
    // In double: a float product can round a point at x.5 the other way.
    const double u = std::round(k.fx * double(p.x) / double(p.z) + k.cx);
    const double v = std::round(k.fy * double(p.y) / double(p.z) + k.cy);
    if (!(u >= 0 && v >= 0 && u < k.width && v < k.height)) {
      ++s.dropped_outside;
      continue;
    }
    const std::size_t j = std::size_t(v) * std::size_t(k.width) + std::size_t(u);
    int& held = out.source_index[j];
    if (held >= 0) {
      ++s.collisions;  // one of the two loses; keep the nearer (the first on ties)
      if (!(p.z < in[std::size_t(held)].z)) continue;
    }
    held = int(i);
  }
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t j = 0; j < n; ++j) {
    PointT& q = (*out.cloud)[j];
    if (out.source_index[j] >= 0) {
      q = in[std::size_t(out.source_index[j])];
      ++s.placed;
    } else {
      q.x = q.y = q.z = kNaN;
      q.r = q.g = q.b = 0;
      q.a = 255;
    }
  }
  return out;
}

PinholeIntrinsics parsePinholeSpec(const std::string& spec, const std::string& what) {
  const std::string expect = " (expected fx,fy,cx,cy,W,H in px, or 'kinect')";
  if (spec == "kinect") return kinectDefaultIntrinsics();
  std::vector<std::string> parts;
  std::stringstream ss(spec);
  for (std::string item; std::getline(ss, item, ',');) parts.push_back(item);
  if (!spec.empty() && spec.back() == ',') parts.push_back("");
  if (parts.size() != 6) throw Error(what + " '" + spec + "': " + std::to_string(parts.size()) + " values" + expect);
  double v[6];
  static const char* names[6] = {"fx", "fy", "cx", "cy", "W", "H"};
  for (int i = 0; i < 6; ++i) {
    std::size_t used = 0;
    try {
      v[i] = std::stod(parts[std::size_t(i)], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < parts[std::size_t(i)].size() && parts[std::size_t(i)][used] == ' ') ++used;
    if (used == 0 || used != parts[std::size_t(i)].size() || !std::isfinite(v[i]))
      throw Error(what + " '" + spec + "': " + names[i] + " '" + parts[std::size_t(i)] + "' is not a number" + expect);
  }
  if (!(v[0] > 0) || !(v[1] > 0)) throw Error(what + " '" + spec + "': focal lengths fx, fy must be positive");
  for (int i = 4; i < 6; ++i)
    if (v[i] != std::floor(v[i]) || v[i] < 1 || v[i] > 16384)
      throw Error(what + " '" + spec + "': " + names[i] + " must be an integer in [1, 16384] px");
  PinholeIntrinsics k;
  k.fx = v[0];
  k.fy = v[1];
  k.cx = v[2];
  k.cy = v[3];
  k.width = int(v[4]);
  k.height = int(v[5]);
  return k;
}

std::string describe(const OrganiseStats& s, const PinholeIntrinsics& k) {
  std::ostringstream o;
  o << s.input << " points -> " << k.width << "x" << k.height << " (fx " << k.fx << ", fy " << k.fy << ", cx " << k.cx
    << ", cy " << k.cy << "): " << s.placed << " pixels, " << s.collisions << " collisions (nearest kept), "
    << s.dropped_invalid + s.dropped_outside << " dropped (" << s.dropped_invalid << " NaN or z <= 0, "
    << s.dropped_outside << " outside the image)";
  return o.str();
}

}  // namespace vsgrasp
