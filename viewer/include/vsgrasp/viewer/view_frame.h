#pragma once
// What vsgrasp-viewer shows, independent of the rendering: frames (an
// organised cloud in the camera's optical frame) with their overlays, either
// computed from the cloud (ROIs and their metric boxes) or read from a grasp
// run (object estimate, finger spaces E1/E2, gripper estimate and its path).
#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vsgrasp/clouds/camera.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/perception/roi.h"

namespace vsgrasp {

// A box pose * [min, max] in the camera frame.
struct OrientedBox {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, 8> corners() const;  // bit 0: x, bit 1: y, bit 2: z (max when set)
};

struct CylinderOverlay {  // camera frame
  Eigen::Vector3d base = Eigen::Vector3d::Zero(),
                  axis = Eigen::Vector3d::UnitY();  // axis: base to top, its length the height
  double radius_m = 0;
};

struct GripperOverlay {  // camera frame
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // m^2
};

struct ViewFrame {
  std::string name;  // what it is (file, snapshot, live frame number)
  Cloud::Ptr cloud;  // organised, camera frame
  PinholeIntrinsics intrinsics;
  std::vector<Roi> rois;
  std::vector<OrientedBox> roi_boxes;  // metric size of each ROI: width x width x height along its axis
  std::optional<CylinderOverlay> object;
  std::vector<OrientedBox> finger_spaces;  // E1, E2
  std::optional<GripperOverlay> gripper;
  std::vector<Eigen::Vector3d> gripper_path;            // the gripper estimates of the run, camera frame
  std::vector<std::pair<std::string, cv::Mat>> images;  // 2D debug images, BGR
};

// Metric box of an ROI: centred on its centroid, y along its axis.
OrientedBox roiBox(const Roi& roi);

struct ViewOptions {
  std::string config_dir;  // empty: defaultConfigDir()
  std::string object;      // ROI size bounds of this object (configs/objects.yaml); empty: generic bounds
  std::uint64_t seed = 1;  // live simulation: placement
};

// A sequence of frames: a PCD file or folder, a TUM RGB-D or PNG-pair folder,
// a grasp run folder (run.json manifest, format "vsgrasp-run": vsgrasp/grasp/
// run_record.h; older unversioned run folders are refused), or a live
// source ("sim", "openni2"). Frames are numbered from 0; live sources grab a
// new frame for each index past the last one.
class ViewSource {
 public:
  virtual ~ViewSource() = default;
  virtual bool live() const { return false; }
  virtual std::size_t size() const = 0;  // frames known so far
  // Throws vsgrasp::Error naming the file or device when the frame cannot be read.
  virtual ViewFrame frame(std::size_t i) = 0;
  virtual std::string describe() const = 0;
};

// Throws vsgrasp::Error naming the path: missing, unreadable, not organised.
std::unique_ptr<ViewSource> openViewSource(const std::string& what, const ViewOptions& o);

}  // namespace vsgrasp
