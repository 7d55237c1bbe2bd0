#pragma once
// Gripper tracking (paper section VI): both fingers found separately with the
// FingerSpaceFilter, flood fill -> largest superpixel -> mean point; the
// one/two-finger cases give one gripper position; a Kalman filter (position,
// velocity) takes it, and failures inflate its covariance.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>

#include "vsgrasp/clouds/camera.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/perception/finger_space_filter.h"

namespace vsgrasp {

class ConfigNode;

struct GripperTrackerParams {
  int max_intensity = 60;                      // colour test: max(R, G, B) of a finger pixel, 0..255
  int min_finger_pixels = 25;                  // the largest superpixel must have at least this many
  double finger_distance_tolerance_m = 0.025;  // |measured - expected finger distance| above this -> failure
  double measurement_std_m = 0.006;            // Kalman: per-axis std of a gripper measurement
  double acceleration_std_m_s2 = 0.5;          // Kalman: white-acceleration process noise
  double failure_inflation = 1.5;              // Kalman: covariance x this on a failed detection
  double initial_std_m = 0.05;                 // Kalman: position std when (re)started from the controller's estimate
  // Search when the fingers are not seen (our extension; the paper's margin is fixed):
  // the margin grows from epsilon by this much per second unseen, up to the cap, and
  // only both fingers at the expected distance count while it is wider than epsilon.
  double search_growth_m_s = 0.03;
  double max_search_margin_m = 0.08;
  // Our extension: correct a finger's mean for the faces the camera sees and place it
  // f_l / 2 behind its seen tip (FingerDetection). false: the paper's "average of the
  // remaining pixels". Set by the method profile (track.finger_position), not perception.yaml.
  bool correct_seen_faces = true;
  void validate() const;
};
GripperTrackerParams parseGripperTrackerParams(const ConfigNode& section);
GripperTrackerParams loadGripperTrackerParams(const std::string& perception_yaml);
GripperTrackerParams loadGripperTrackerParams(const ConfigNode& perception_yaml);  // loaded

struct FingerDetection {
  bool detected = false;
  // Centre of the finger: across it, the superpixel's mean less the offset of a
  // box's visible faces towards the camera (visibleBoxCentroidOffset); along it,
  // f_l / 2 behind its tip (5th percentile along z_G). Without correct_seen_faces:
  // the superpixel's mean.
  Eigen::Vector3d position_in_camera = Eigen::Vector3d::Zero();
  int pixels = 0;            // of the largest superpixel
  int candidate_pixels = 0;  // points that passed the finger-space filter
};

struct GripperObservation {
  std::array<FingerDetection, 2> fingers;
  // The gripper's grasp centre G(0, 0, -f_l / 2), camera frame; empty on failure.
  std::optional<Eigen::Vector3d> gripper_in_camera;
  std::string failure;  // why there is no measurement
  double time_ms = 0;
};

struct GripperDebug {
  std::array<FingerSpaceDebug, 2> fingers;
};

// The grasp centre in the gripper basis: between the fingers, half-way along them.
Eigen::Vector3d graspCentreInGripper(const GripperGeometry& g);
// The paper's finger-space geometry for a commanded inner opening (g_w = opening + f_w), margin epsilon.
FingerGeometry fingerGeometry(const GripperGeometry& g, double opening_m);

// Where the mean of a box's visible surface points lies relative to its centre, seen
// along `towards_camera` (unit, from the box to the camera): the faces facing the
// camera, each weighted by its projected area (points per pixel), pull the mean
// towards the camera. `axes` are the box's unit axes as columns, `half_extents` along them.
Eigen::Vector3d visibleBoxCentroidOffset(const Eigen::Matrix3d& axes, const Eigen::Vector3d& half_extents,
                                         const Eigen::Vector3d& towards_camera);

class GripperDetector {
 public:
  GripperDetector(const GripperTrackerParams& p, const GripperGeometry& g);
  // `T_camera_gripper` from the nominal kinematics and the camera model;
  // `opening_m` the commanded inner opening (sets g_w = opening + f_w).
  // `margin_m` > epsilon (a search): only two fingers at the expected distance count.
  GripperObservation detect(const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr& cloud, const PinholeIntrinsics& k,
                            const Eigen::Isometry3d& T_camera_gripper, double opening_m, GripperDebug* debug = nullptr,
                            double margin_m = -1);
  // The margin for a search after `unseen_s` seconds without the fingers.
  double searchMargin(double unseen_s) const;

 private:
  FingerDetection finger(const pcl::PointCloud<pcl::PointXYZRGBA>& cloud, const pcl::Indices& candidates, int width);
  GripperTrackerParams p_;
  GripperGeometry g_;
  FingerSpaceFilter<pcl::PointXYZRGBA> filter_;
  Eigen::Matrix3d gripper_axes_in_camera_ = Eigen::Matrix3d::Identity();
};

// Constant-velocity Kalman filter of a 3D point.
class PointKalmanFilter {
 public:
  explicit PointKalmanFilter(const GripperTrackerParams& p) : p_(p) {}
  void reset(const Eigen::Vector3d& position, double time_s);
  bool initialised() const { return initialised_; }
  void predict(double time_s);
  void update(const Eigen::Vector3d& measurement);
  void failure();  // a frame without a measurement: P x failure_inflation (bounded), velocity halved
  Eigen::Vector3d position() const { return x_.head<3>(); }
  Eigen::Vector3d velocity() const { return x_.tail<3>(); }
  Eigen::Matrix3d positionCovariance() const { return P_.topLeftCorner<3, 3>(); }
  // Largest position standard deviation (sqrt of the largest eigenvalue), m.
  double uncertainty_m() const;

 private:
  GripperTrackerParams p_;
  bool initialised_ = false;
  double t_ = 0;
  Eigen::Matrix<double, 6, 1> x_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> P_ = Eigen::Matrix<double, 6, 6>::Identity();
};

}  // namespace vsgrasp
