#pragma once
// Images of the paper's Fig. "Depth segmentation in six images" and the data
// of Fig. "Example of derivatives estimations for a column".
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "vsgrasp/perception/roi_extractor.h"

namespace vsgrasp {

struct SegmentationFigure {
  // In the paper's order: depth image, detected contours, contours after
  // dilation, superpixels, filtered superpixels, detected ROIs (red over colour);
  // ROIs dropped for standing on nothing in magenta (below the supporting
  // plane: orange) in the last two.
  std::vector<std::pair<std::string, cv::Mat>> panels;  // file stem, CV_8UC3
};
SegmentationFigure renderSegmentationFigure(const cv::Mat& color, const RoiResult& result);

// CV_16UC1: 0 where no ROI, i + 1 inside the i-th ROI of `rois`.
cv::Mat roiLabelImage(const std::vector<Roi>& rois, cv::Size size);

// CSV (';'-separated, as the paper's figure data) for image column `u`:
// row; depth_mm; d1_k1=1; d1_k1=3; d2_k1=1_k2=2; d2_k1=3_k2=6 (absolute values,
// mm/px and mm/px^2; empty where undefined).
std::string columnDerivativesCsv(const cv::Mat& depth_m, int u);

}  // namespace vsgrasp
