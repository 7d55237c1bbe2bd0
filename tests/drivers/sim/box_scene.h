#pragma once
// The occlusion scene both depth-sensor-model suites use: a box in front of a wall.
#include "vsgrasp/clouds/synthetic_scene.h"

namespace vsgrasp::test {

// A box (front face at 0.95 m) in front of a wall at 2 m, seen straight on from boxCamera().
inline SyntheticScene boxBeforeWall() {
  SyntheticScene s;
  s.planes.push_back({{2.0, 0, 0}, {-1, 0, 0}, {}});
  SceneBox box;
  box.pose.translation() = Eigen::Vector3d(1.0, 0, 0.5);
  box.half_extents = {0.05, 0.1, 0.1};
  s.boxes.push_back(box);
  return s;
}
inline Eigen::Isometry3d boxCamera() { return lookAt({0, 0, 0.5}, {1, 0, 0.5}); }

}  // namespace vsgrasp::test
