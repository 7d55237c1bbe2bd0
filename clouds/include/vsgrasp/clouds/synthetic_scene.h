#pragma once
// Analytic ray casting of simple primitives (planes, boxes, upright or tilted
// cylinders) into a noise-free RGB-D frame. Used to generate test frames with
// exactly known geometry and the demo frame shipped with the project.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "vsgrasp/clouds/rgbd_frame.h"

namespace vsgrasp {

struct SceneMaterial {
  cv::Vec3b bgr{200, 200, 200};
  // Checkerboard texture (two colours) with this cell size in metres; 0 = flat.
  double checker_m = 0.0;
  cv::Vec3b bgr2{40, 40, 40};
  // Image texture (CV_8UC3), repeated every texture_size_m (width, height) of
  // surface coordinates: around and along a cylinder (a label), in-plane for
  // planes and box faces. Takes precedence over the checkerboard.
  cv::Mat texture;
  cv::Size2d texture_size_m{0.2, 0.2};
};

struct ScenePlane {
  Eigen::Vector3d point, normal;  // world frame
  SceneMaterial material;
};
struct SceneBox {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // box centre in world
  Eigen::Vector3d half_extents{0.05, 0.05, 0.05};          // m
  SceneMaterial material;
};
struct SceneCylinder {
  Eigen::Vector3d base;                             // centre of the bottom disc, world
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit
  double radius_m = 0.03, height_m = 0.2;
  SceneMaterial material;
  // Radius at the top; < 0: radius_m (a cylinder), else a truncated cone (a
  // bottle's shoulder).
  double top_radius_m = -1.0;
};

struct SyntheticScene {
  std::vector<ScenePlane> planes;
  std::vector<SceneBox> boxes;
  std::vector<SceneCylinder> cylinders;

  // Renders depth (metres along the optical axis, NaN where nothing is hit or
  // beyond max_range_m) and colour. T_world_camera is the optical frame's pose.
  RgbdFrame render(const PinholeIntrinsics& k, const Eigen::Isometry3d& T_world_camera,
                   double max_range_m = 10.0) const;
  // Index of the primitive each pixel sees (CV_32SC1): -1 none, then planes,
  // boxes, cylinders in order. Ground truth for segmentation tests.
  cv::Mat labels(const PinholeIntrinsics& k, const Eigen::Isometry3d& T_world_camera, double max_range_m = 10.0) const;
};

// A product-label-like colour texture (CV_8UC3): blobs, bars and stripes at
// random, rich in corners and blobs for feature detectors; same seed, same label.
cv::Mat makeLabelTexture(unsigned seed, int width_px = 512, int height_px = 256);

// A pose for a camera at `eye` looking at `target` with world z up.
Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

// The Xtion-like 640x480 intrinsics used by tests and the demo (fx = fy = 525).
PinholeIntrinsics defaultSyntheticIntrinsics();

// The demo scene: a table with a box and two cylinders, seen from above the
// arm's base as in the paper.
SyntheticScene demoTableScene();
Eigen::Isometry3d demoCameraPose();

}  // namespace vsgrasp
