#pragma once
// DepthEdgeFilter: the paper's depth-edge detection (§III) as a PCL filter on
// organised clouds. filter(indices) returns the points on (dilated) contours;
// with setNegative(true), the valid points off contours (superpixel
// candidates). Points outside setIndices() are treated as missing depth.
// The intermediate images (derivatives, jump and crease edges, contours) are
// kept for inspection via getEdgeImages(). In noise_scaled mode each cloud's
// thresholds come from its own depth noise (getThresholdReport() says which
// noise and thresholds were used); the focal length is setFocalLength()'s, or
// estimated from the cloud's organised grid.
#include <pcl/filters/filter_indices.h>

#include <memory>

#include "vsgrasp/perception/depth_edges.h"

namespace vsgrasp {

// The pcl::FilterIndices contract (as pcl::PassThrough):
//   inside    = the valid points (finite depth > 0) on the dilated contours
//               (DepthEdgeImages::dilated_contours);
//   filter()  returns the inside points of setIndices(), in their order;
//   setNegative(true) returns the valid points of setIndices() off the
//               contours (the superpixel candidates);
//   removed   = the rest of setIndices(): points with missing depth are
//               removed in both modes, never returned (getRemovedIndices()
//               when constructed with extract_removed_indices = true);
//   setKeepOrganized(true) + filter(cloud): the input's size, removed points'
//               x, y, z set to the user filter value (NaN by default), points
//               outside setIndices() left as they are (as pcl::CropBox).
// Points outside setIndices() count as missing depth for the edges, so none
// is found at the border of the index set.
template <typename PointT>
class DepthEdgeFilter : public pcl::FilterIndices<PointT> {
 public:
  using PointCloud = typename pcl::FilterIndices<PointT>::PointCloud;
  using Ptr = std::shared_ptr<DepthEdgeFilter<PointT>>;
  using ConstPtr = std::shared_ptr<const DepthEdgeFilter<PointT>>;

  DepthEdgeFilter(bool extract_removed_indices = false) : pcl::FilterIndices<PointT>(extract_removed_indices) {
    this->filter_name_ = "DepthEdgeFilter";
  }

  void setParams(const DepthEdgeParams& p) { p.validate(), params_ = p; }
  const DepthEdgeParams& getParams() const { return params_; }
  // Setters validate their value and throw vsgrasp::Error naming the parameter.
  void setDerivativeSpans(int k1_px, int k2_px);
  void setJumpThreshold(double mm_per_px) {
    update([&](auto& p) { p.jump_threshold_mm_px = mm_per_px; });
  }
  void setConvexThreshold(double mm_per_px2) {
    update([&](auto& p) { p.convex_threshold_mm_px2 = mm_per_px2; });
  }
  void setConcaveThreshold(double mm_per_px2) {
    update([&](auto& p) { p.concave_threshold_mm_px2 = mm_per_px2; });
  }
  void setThresholdMode(DepthEdgeParams::Mode m) { params_.mode = m; }
  void setUseCreases(bool on) { params_.use_creases = on; }
  // Focal length in px for the geometric floors of noise_scaled mode; <= 0:
  // estimate it from the cloud (x = (u - cx) z / f on its grid).
  void setFocalLength(double f_px) { focal_px_ = f_px; }

  // Computes the edge images only, without listing points (the ROI pipeline
  // reads the images). Returns false, like PCL's initCompute, without input.
  bool computeEdges();

  const DepthEdgeImages& getEdgeImages() const { return images_; }
  const cv::Mat& getDepthImage() const { return depth_; }  // CV_32FC1 m, as filtered
  // The noise estimate and the thresholds of the last cloud.
  const EdgeThresholdReport& getThresholdReport() const { return report_; }
  // f from an organised cloud's grid (x = (u - cx) z / f); throws vsgrasp::Error
  // with too few valid points.
  static double estimateFocalLength(const PointCloud& cloud);

 protected:
  void applyFilter(pcl::Indices& indices) override;

 private:
  void computeImages();
  template <typename Fn>
  void update(Fn&& fn) {
    DepthEdgeParams p = params_;
    fn(p);
    p.validate();
    params_ = p;
  }
  DepthEdgeParams params_;
  double focal_px_ = 0.0;
  EdgeThresholdReport report_;
  DepthEdgeImages images_;
  cv::Mat depth_;
};

}  // namespace vsgrasp
