#pragma once
// A MuJoCo model and its state, with headless RGB-D rendering (EGL, Mesa's
// surfaceless platform). Scenes are MJCF files in configs/sim/.
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "vsgrasp/clouds/camera.h"

struct mjModel_;
struct mjData_;

namespace vsgrasp {

class MujocoWorld {
 public:
  // Loads an MJCF file. Throws vsgrasp::Error naming the file and MuJoCo's
  // message for missing or invalid files. MuJoCo's error handler is replaced
  // process-wide so it never waits on stdin ("Press Enter to exit").
  explicit MujocoWorld(const std::string& mjcf_path);
  ~MujocoWorld();
  MujocoWorld(const MujocoWorld&) = delete;
  MujocoWorld& operator=(const MujocoWorld&) = delete;

  mjModel_* model() const { return m_; }
  const std::string& path() const { return path_; }  // the MJCF file
  mjData_* data() const { return d_; }
  double time() const;
  double timestep() const;  // the physics step (s), the MJCF's option timestep
  void step(int n = 1);
  // Called before every physics step (simulated drivers: speed limits, gravity compensation).
  // Returns a handle for removePreStep.
  int addPreStep(std::function<void()> hook);
  void removePreStep(int handle);
  void forward();

  int cameraId(const std::string& name) const;  // throws naming the camera
  int bodyId(const std::string& name) const;
  int siteId(const std::string& name) const;
  int jointId(const std::string& name) const;
  int actuatorId(const std::string& name) const;
  int geomId(const std::string& name) const;

  // Bodies' state and contacts, for observers that do not include MuJoCo (the
  // referee, grasp/experiments). Ids from bodyId(); 0 is the world.
  Eigen::Vector3d bodyPosition(int body) const;  // its frame's origin, world frame
  Eigen::Quaterniond bodyOrientation(int body) const;
  int bodyParent(int body) const;
  int bodyRoot(int body) const;  // the top body of its tree (a child of the world)
  std::string bodyName(int body) const;
  // The other body of every active contact of `body`, in MuJoCo's contact order.
  std::vector<int> bodiesTouching(int body) const;

  // Pinhole intrinsics of a camera at the offscreen size (fy from fovy, fx = fy,
  // centre at (W - 1) / 2, (H - 1) / 2 in our pixel-centre convention).
  PinholeIntrinsics intrinsics(int camera) const;
  // Pose of the camera's optical frame (x right, y down, z forward) in the world.
  Eigen::Isometry3d cameraPose(int camera) const;
  // Renders colour (CV_8UC3 BGR) and depth (CV_32FC1 metres along the optical
  // axis, NaN where nothing is hit) from a camera.
  void render(int camera, cv::Mat& bgr, cv::Mat& depth_m);

 private:
  struct Renderer;
  mjModel_* m_ = nullptr;
  mjData_* d_ = nullptr;
  std::unique_ptr<Renderer> renderer_;
  std::string path_;
  std::vector<std::pair<int, std::function<void()>>> pre_step_;
  int next_hook_ = 0;
};

}  // namespace vsgrasp
