#include "vsgrasp/perception/features.h"

#include <cmath>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/perception/surf.h"

namespace vsgrasp {

const std::vector<std::string>& featureDetectorNames() {
  static const std::vector<std::string> names = {"surf", "sift", "orb", "akaze"};
  return names;
}

void FeatureParams::validate() const {
  bool known = false;
  for (const auto& n : featureDetectorNames()) known = known || n == detector;
  if (!known) throw Error("features: unknown detector '" + detector + "'; known: surf, sift, orb, akaze");
  if (!(hessian_threshold >= 0) || !std::isfinite(hessian_threshold))
    throw Error("features: hessian_threshold must be >= 0, got " + std::to_string(hessian_threshold));
  if (octaves < 1 || octaves > 8) throw Error("features: octaves must be in [1, 8], got " + std::to_string(octaves));
  if (octave_layers < 1 || octave_layers > 8)
    throw Error("features: octave_layers must be in [1, 8], got " + std::to_string(octave_layers));
  if (max_features < 0) throw Error("features: max_features must be >= 0, got " + std::to_string(max_features));
}

FeatureParams parseFeatureParams(const ConfigNode& f) {
  FeatureParams p;
  p.detector = f.choice("detector", featureDetectorNames());
  p.hessian_threshold = f.number("hessian_threshold", 0.0, 1e6);
  p.octaves = f.integer("octaves", 1, 8);
  p.octave_layers = f.integer("octave_layers", 1, 8);
  p.extended = f.flag("extended");
  p.upright = f.flag("upright");
  p.upsample = f.flag("upsample");
  p.max_features = f.integer("max_features", 0, 1000000);
  f.rejectUnknownKeys();
  return p;
}

cv::Ptr<cv::Feature2D> makeFeatureDetector(const FeatureParams& p) {
  p.validate();
  if (p.detector == "surf")
    return Surf::create(p.hessian_threshold, p.octaves, p.octave_layers, p.extended, p.upright, p.upsample);
  if (p.detector == "sift") return cv::SIFT::create(p.max_features);
  if (p.detector == "orb") return cv::ORB::create(p.max_features == 0 ? 100000 : p.max_features);
  return cv::AKAZE::create();
}

}  // namespace vsgrasp
