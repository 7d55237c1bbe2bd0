#pragma once
// Feature detectors by name (configs/perception.yaml `features`), SURF by
// default; the others are OpenCV's free ones, for comparison or where SURF's
// patents are a concern.
#include <opencv2/features2d.hpp>
#include <string>
#include <vector>

namespace vsgrasp {

class ConfigNode;

struct FeatureParams {
  std::string detector = "surf";   // surf | sift | orb | akaze
  double hessian_threshold = 400;  // SURF
  int octaves = 4, octave_layers = 2;
  bool extended = false, upright = false;
  bool upsample = false;    // SURF on the image doubled, from octave -1 (Surf::setUpsample)
  int max_features = 1000;  // ORB, SIFT (0 = unlimited for SIFT)
  void validate() const;
};

FeatureParams parseFeatureParams(const ConfigNode& section);
const std::vector<std::string>& featureDetectorNames();

// Throws vsgrasp::Error listing the known names for an unknown detector.
cv::Ptr<cv::Feature2D> makeFeatureDetector(const FeatureParams& p);

}  // namespace vsgrasp
