#pragma once
// RGB-D frame <-> organised PCL cloud, and the pixel <-> point-index mapping
// that gives every cloud ROI an exact 2D projection.
//
// The organised cloud has width x height points in row-major pixel order:
// index = v * width + u. Missing depth becomes a point with NaN x, y, z (PCL's
// convention, is_dense = false); its colour is kept. The camera pose travels in
// sensor_origin_ / sensor_orientation_ and the stamp in header.stamp
// (microseconds, PCL's convention), so PCD files keep the pose as VIEWPOINT.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <opencv2/core.hpp>
#include <vector>

#include "vsgrasp/clouds/rgbd_frame.h"

namespace vsgrasp {

using PointT = pcl::PointXYZRGBA;
using Cloud = pcl::PointCloud<PointT>;

// Frame -> organised cloud. Throws vsgrasp::Error if the frame is inconsistent.
Cloud::Ptr frameToCloud(const RgbdFrame& frame);

// Organised cloud -> frame, with the given intrinsics (depth = z, colour = rgb).
// frame -> cloud -> frame is exact. Throws vsgrasp::Error naming `what` when the
// cloud is not organised or its size differs from the intrinsics'.
RgbdFrame cloudToFrame(const Cloud& cloud, const PinholeIntrinsics& k, const std::string& what = "cloud");

// Throws vsgrasp::Error naming `what` unless the cloud is organised (height > 1).
void requireOrganized(const Cloud& cloud, const std::string& what);

inline int pixelToIndex(int u, int v, int width) { return v * width + u; }
inline cv::Point indexToPixel(int index, int width) { return {index % width, index / width}; }

// Point indices of an organised cloud <-> CV_8UC1 mask (255 = in the set).
cv::Mat indicesToMask(const std::vector<int>& indices, int width, int height);
std::vector<int> maskToIndices(const cv::Mat& mask);

}  // namespace vsgrasp
