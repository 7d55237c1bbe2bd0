#pragma once
// The depth noise a frame was measured to have and the edge thresholds it
// was processed with, as the commands report them (text and JSON).
#include <nlohmann/json.hpp>

#include "vsgrasp/perception/roi_extractor.h"

namespace vsgrasp::cli {

inline std::string describeThresholds(const EdgeThresholdReport& r, const RoiParams& p) {
  return describe(r, p.edges.mode);
}

inline nlohmann::json thresholdReportJson(const EdgeThresholdReport& r, const RoiParams& p) {
  const DepthEdgeParams& t = r.resolved;
  nlohmann::json j = {{"threshold_mode", toString(p.edges.mode)},
                      {"camera_profile", p.camera_profile},
                      {"thresholds_at_1m",
                       {{"jump_mm_per_px", t.jump_threshold_mm_px},
                        {"convex_mm_per_px2", t.convex_threshold_mm_px2},
                        {"concave_mm_per_px2", t.concave_threshold_mm_px2}}}};
  if (p.edges.mode != DepthEdgeParams::Mode::NoiseScaled) return j;
  j["estimated"] = !r.from_profile;
  j["focal_px"] = r.focal_px;
  j["samples"] = r.noise.samples;
  j["sigma_d2_mm_per_px2_at_1m"] = r.sigma_d2_mm_px2;
  if (r.from_profile)
    j["reason"] = r.noise.reason;
  else
    j["sigma_z_mm_at_1m"] = r.noise.sigma_z_mm;
  nlohmann::json bins = nlohmann::json::array();
  for (const DepthNoiseBin& b : r.noise.bins)
    bins.push_back({{"z_m", b.z_m}, {"samples", b.samples}, {"sigma_d2_mm_per_px2", b.sigma_d2_mm_px2}});
  j["bins"] = bins;
  return j;
}

}  // namespace vsgrasp::cli
