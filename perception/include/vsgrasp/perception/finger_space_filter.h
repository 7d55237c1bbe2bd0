#pragma once
// FingerSpaceFilter: keeps the points of an organised RGB cloud that may
// belong to one finger of the gripper — the paper's space E_i (Eq.
// FingerPosWithMargin) placed with the nominal arm kinematics:
//
//   E_i = { G(x,y,z) | x in [(s_i g_w - f_w)/2 - eps, (s_i g_w + f_w)/2 + eps],
//                      y in [-f_t/2 - eps, f_t/2 + eps],  z in [-f_l - eps, eps] }
//
// with s_1 = -1, s_2 = +1, G the gripper basis (configs/robot.yaml). Tests run
// cheapest first, as in the paper: inside the bounding rectangle of the
// projected box, inside the projected polygon, colour (dark fingers), then the
// 3D test of the point in G.
//
// As a pcl::FilterIndices (contract as pcl::PassThrough):
//   inside    = the finite points passing all four tests;
//   filter()  returns the inside points of setIndices(), in their order;
//   setNegative(true) returns the other finite points of setIndices();
//   removed   = the rest of setIndices(): non-finite points are removed in
//               both modes, never returned (getRemovedIndices() when
//               constructed with extract_removed_indices = true);
//   setKeepOrganized(true) + filter(cloud): the input's size, removed points'
//               x, y, z set to the user filter value (NaN by default; colour
//               kept), points outside setIndices() left as they are (as
//               pcl::CropBox).
// The debug images only show the pixels of setIndices().
#include <pcl/filters/filter_indices.h>
#include <pcl/memory.h>

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "vsgrasp/clouds/camera.h"

namespace vsgrasp {

// Axis-aligned box in the gripper basis G, metres.
struct FingerSpace {
  Eigen::Vector3d min, max;
  std::array<Eigen::Vector3d, 8> corners() const;
  bool contains(const Eigen::Vector3d& p_G) const {
    return (p_G.array() >= min.array()).all() && (p_G.array() <= max.array()).all();
  }
};

struct FingerGeometry {
  double gripper_width_m = 0.13;      // g_w: distance between the finger centres (opening + f_w)
  double finger_width_m = 0.02;       // f_w
  double finger_thickness_m = 0.015;  // f_t
  double finger_length_m = 0.06;      // f_l
  double max_error_m = 0.04;          // epsilon
};
// E_i for finger i in {1, 2}.
FingerSpace fingerSpace(const FingerGeometry& g, int finger);

// What each test said about each pixel of the last run (the paper's Fig.
// "Filtering a region of interest"); CV_8UC1 masks, CV_8UC3 space check.
struct FingerSpaceDebug {
  cv::Rect rectangle;     // bounding rectangle of the projected box, clipped to the image
  cv::Mat in_projection;  // inside the projected polygon
  cv::Mat colour_match;   // ... and dark enough
  cv::Mat space_check;    // B, G, R = 255 where the x, y, z range of E_i holds
  cv::Mat filtered;       // all tests passed
};

template <typename PointT>
class FingerSpaceFilter : public pcl::FilterIndices<PointT> {
 public:
  using PointCloud = typename pcl::FilterIndices<PointT>::PointCloud;
  using Ptr = std::shared_ptr<FingerSpaceFilter<PointT>>;
  using ConstPtr = std::shared_ptr<const FingerSpaceFilter<PointT>>;
  PCL_MAKE_ALIGNED_OPERATOR_NEW

  FingerSpaceFilter(bool extract_removed_indices = false) : pcl::FilterIndices<PointT>(extract_removed_indices) {
    this->filter_name_ = "FingerSpaceFilter";
  }

  // The gripper basis G in the camera's optical frame (nominal kinematics and camera model).
  void setGripperPose(const Eigen::Isometry3d& T_camera_gripper) { T_camera_gripper_ = T_camera_gripper; }
  void setIntrinsics(const PinholeIntrinsics& k) { intrinsics_ = k; }
  // Throws vsgrasp::Error naming the value when a length is not positive or finger is not 1 or 2.
  void setSpace(const FingerGeometry& g, int finger);
  const FingerSpace& getSpace() const { return space_; }
  // A pixel matches the finger colour when max(R, G, B) <= this (0..255).
  void setMaxIntensity(int v);
  void setDebug(FingerSpaceDebug* debug) { debug_ = debug; }

  using pcl::FilterIndices<PointT>::filter;

 protected:
  void applyFilter(pcl::Indices& indices) override;

 private:
  // 1. The 8 corners projected: their convex hull and its bounding rectangle
  // clipped to the image (the whole image, no hull, when one is behind the camera).
  cv::Rect projectSpace(int w, int h, std::vector<cv::Point2f>& hull, bool& behind) const;
  // 2-4 on the rectangle's pixels: keep_ = 1 where every test passed.
  void markFingerPixels(const PointCloud& cloud, const cv::Rect& rect, const std::vector<cv::Point2f>& hull,
                        bool behind, bool restricted);
  // 3-4 on one pixel (u, v): dark enough and, in G, inside E_i.
  bool darkAndInSpace(const PointT& pt, const Eigen::Isometry3d& T_gripper_camera, int u, int v) const;
  // The kept pixels as the filter's answer (negative: the other finite points).
  void collectIndices(const PointCloud& cloud, const cv::Rect& rect, pcl::Indices& indices);
  Eigen::Isometry3d T_camera_gripper_ = Eigen::Isometry3d::Identity();
  PinholeIntrinsics intrinsics_;
  FingerSpace space_{};
  int max_intensity_ = 60;
  bool space_set_ = false;
  FingerSpaceDebug* debug_ = nullptr;
  std::vector<char> allowed_;  // per point: inside setIndices(); reused between frames
  std::vector<char> keep_;     // per pixel of the projected rectangle: passed every test
};

}  // namespace vsgrasp
