#include "vsgrasp/perception/segmentation_debug.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <sstream>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

namespace {

cv::Mat depthPanel(const cv::Mat& depth_m) {
  double lo = 0, hi = 0;
  cv::Mat valid = depth_m == depth_m;  // false at NaN
  cv::minMaxLoc(depth_m, &lo, &hi, nullptr, nullptr, valid);
  cv::Mat grey(depth_m.size(), CV_8UC1, cv::Scalar(0));
  const double span = std::max(hi - lo, 1e-6);
  for (int v = 0; v < depth_m.rows; ++v)
    for (int u = 0; u < depth_m.cols; ++u) {
      const float z = depth_m.at<float>(v, u);
      if (std::isfinite(z)) grey.at<uchar>(v, u) = uchar(40 + 215 * (1.0 - (z - lo) / span));  // near = bright
    }
  cv::Mat out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  return out;
}

cv::Mat binaryPanel(const cv::Mat& mask) {
  cv::Mat out;
  cv::cvtColor(mask, out, cv::COLOR_GRAY2BGR);
  return out;
}

cv::Vec3b labelColour(int label) {
  // A fixed pseudo-random colour per label, never black.
  unsigned x = unsigned(label) * 2654435761u;
  return cv::Vec3b(uchar(64 + (x & 0xBF)), uchar(64 + ((x >> 8) & 0xBF)), uchar(64 + ((x >> 16) & 0xBF)));
}

cv::Mat labelPanel(const cv::Mat& labels) {
  cv::Mat out(labels.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  for (int v = 0; v < labels.rows; ++v)
    for (int u = 0; u < labels.cols; ++u) {
      const int l = labels.at<int>(v, u);
      if (l > 0) out.at<cv::Vec3b>(v, u) = labelColour(l);
    }
  return out;
}

// A ROI dropped for standing on nothing (BGR): orange below the supporting
// plane, magenta in the air.
cv::Vec3b unsupportedColour(SupportKind k) {
  return k == SupportKind::Below ? cv::Vec3b(0, 140, 255) : cv::Vec3b(255, 0, 255);
}

}  // namespace

SegmentationFigure renderSegmentationFigure(const cv::Mat& color, const RoiResult& r) {
  SegmentationFigure fig;
  fig.panels.emplace_back("1_depth_image", depthPanel(r.depth_m));
  fig.panels.emplace_back("2_detected_contours", binaryPanel(r.edges.contours));
  fig.panels.emplace_back("3_dilated_contours", binaryPanel(r.edges.dilated_contours));
  fig.panels.emplace_back("4_superpixels", labelPanel(r.superpixels.labels));
  cv::Mat filtered(r.depth_m.size(), CV_8UC3, cv::Scalar(0, 0, 0));  // accepted clusters, one colour each
  for (const Roi& roi : r.rois)
    for (const auto i : roi.indices)
      filtered.at<cv::Vec3b>(int(i) / filtered.cols, int(i) % filtered.cols) = labelColour(roi.cluster + 1);
  // Of the right size but standing on nothing (region_support.h), in colours
  // of their own: magenta for none, orange for below the supporting plane.
  for (const Roi& roi : r.unsupported) {
    const cv::Vec3b c = unsupportedColour(roi.support.kind);
    for (const auto i : roi.indices) filtered.at<cv::Vec3b>(int(i) / filtered.cols, int(i) % filtered.cols) = c;
  }
  fig.panels.emplace_back("5_filtered_superpixels", filtered);
  cv::Mat tagged = color.empty() ? cv::Mat(r.depth_m.size(), CV_8UC3, cv::Scalar(0, 0, 0)) : color.clone();
  for (const Roi& roi : r.rois) {
    cv::Mat sub = tagged(roi.bbox);
    for (int v = 0; v < roi.mask.rows; ++v)
      for (int u = 0; u < roi.mask.cols; ++u)
        if (roi.mask.at<uchar>(v, u)) {
          cv::Vec3b& px = sub.at<cv::Vec3b>(v, u);
          px = cv::Vec3b(px[0] / 2, px[1] / 2, uchar(128 + px[2] / 2));  // tint red
        }
    cv::rectangle(tagged, roi.bbox, cv::Scalar(0, 0, 255), 1);
  }
  for (const Roi& roi : r.unsupported)  // dropped: their box only
    cv::rectangle(tagged, roi.bbox, cv::Scalar(cv::Vec3d(unsupportedColour(roi.support.kind))), 1);
  fig.panels.emplace_back("6_detected_rois", tagged);
  // Not in the paper's figure: the two kinds of edges before they are joined.
  fig.panels.emplace_back("edges_jump", binaryPanel(r.edges.jump_edges));
  fig.panels.emplace_back("edges_crease", binaryPanel(r.edges.crease_edges));
  return fig;
}

cv::Mat roiLabelImage(const std::vector<Roi>& rois, cv::Size size) {
  if (rois.size() > 65535) throw Error("roi label image: more than 65535 ROIs");
  cv::Mat out(size, CV_16UC1, cv::Scalar(0));
  const int w = size.width;
  for (std::size_t i = 0; i < rois.size(); ++i)
    for (const auto idx : rois[i].indices) out.at<std::uint16_t>(int(idx) / w, int(idx) % w) = std::uint16_t(i + 1);
  return out;
}

std::string columnDerivativesCsv(const cv::Mat& depth_m, int u) {
  if (u < 0 || u >= depth_m.cols)
    throw Error("column " + std::to_string(u) + " is outside the image (0.." + std::to_string(depth_m.cols - 1) + ")");
  DepthEdgeParams a, b;
  a.k1_px = 1, a.k2_px = 2, b.k1_px = 3, b.k2_px = 6;
  DepthEdgeImages ea, eb;
  computeDepthEdges(depth_m, a, ea);
  computeDepthEdges(depth_m, b, eb);
  std::ostringstream csv;
  csv << "row;depth_mm;d1_k1=1;d1_k1=3;d2_k1=1_k2=2;d2_k1=3_k2=6\n";
  auto cell = [&](float x) {
    if (std::isfinite(x)) csv << std::abs(x);
  };
  for (int v = 0; v < depth_m.rows; ++v) {
    csv << v << ";";
    cell(depth_m.at<float>(v, u) * 1000.f);
    csv << ";";
    cell(ea.d1_v.at<float>(v, u));
    csv << ";";
    cell(eb.d1_v.at<float>(v, u));
    csv << ";";
    cell(ea.d2_v.at<float>(v, u));
    csv << ";";
    cell(eb.d2_v.at<float>(v, u));
    csv << "\n";
  }
  return csv.str();
}

}  // namespace vsgrasp
