#pragma once
// One grasp trial on the MuJoCo work cell: the reference database of the
// simulated object (built from ~50 simulated frames and cached), the cell with
// a fresh placement, the simulated drivers, the referee, the task.
#include <functional>
#include <string>

#include "vsgrasp/grasp/grasp_task.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/rgbd_camera.h"
#include "vsgrasp/sim/sim_config.h"

namespace vsgrasp {

class SimCell;

// Watches the simulation's contacts and the object's pose for the outcome
// (limits: sim.yaml `referee`).
class SimReferee : public GraspReferee {
 public:
  SimReferee(SimCell& cell, const std::string& object);
  void onPhase(Phase p) override;
  void onFrame() override;
  bool touchedBeforeClosing() const override { return touched_; }
  bool objectKnockedOver() const override;
  bool heldByBothFingers() const override;
  double objectRise_m() const override;
  Eigen::Vector3d objectPosition() const;  // body origin (the base of its axis), base frame
  const std::string& firstTouch() const { return first_touch_; }  // "body at t s", empty if none

 private:
  SimCell& cell_;
  RefereeParams limits_;
  int body_, left_, right_, arm_root_;
  Phase phase_ = Phase::Detect;
  bool touched_ = false;
  std::string first_touch_;
  Eigen::Vector3d start_;
};

struct SimDatabaseOptions {
  std::string config_dir, cache_dir;  // cache_dir empty: defaultCacheDir()
  int frames = 50;                    // the paper: 50 RGB-D images per object
  std::uint64_t seed = 1000;          // placements of the database frames (not the trials')
  bool quiet = false;
  std::string profile = kDefaultProfile;  // method profile: its mount is the camera's (a moved one goes into the key)
};
// $VSGRASP_CACHE_DIR, else $XDG_CACHE_HOME/vsgrasp, else ~/.cache/vsgrasp.
std::string defaultCacheDir();
// Loads the cached database of `object` when the scene, assets, configs and
// parameters are unchanged (a content hash names the file), else builds and caches it.
ReferenceDatabase simulatedReferenceDatabase(const std::string& object, const SimDatabaseOptions& o,
                                             std::string* cache_file = nullptr, bool* was_cached = nullptr);

// The drivers a simulated trial hands to the task. A decorator may put
// wrappers of its own in their place (tests inject faults this way:
// tests/grasp/fault_drivers.h); the wrappers must outlive the trial.
struct SimDrivers {
  RgbdCamera* camera = nullptr;
  Arm* arm = nullptr;
  PanTilt* pan_tilt = nullptr;
};
using SimDriverDecorator = std::function<SimDrivers(const SimDrivers& sim, SimCell& cell)>;

struct SimTrialOptions {
  std::string object = "water_bottle";
  GraspMethod method = GraspMethod::VGG;
  double model_error_m = 0;  // length of the random vector added to the camera-arm transform
  std::uint64_t seed = 1;
  std::string config_dir;    // empty: defaultConfigDir()
  std::string cache_dir;
  SimDriverDecorator decorate_drivers;  // empty: the simulated drivers as they are
  std::string profile = kDefaultProfile;  // method profile: a name (configs/profiles/NAME.yaml) or a path
};

// A method profile's simulation parts: the mount (sim.pan_axis_m), the pan-tilt home
// (sim.yaml's, or, camera.home facing_placement, the pan and tilt of `robot`'s mount
// pointing at the placement centre on the table) and the elbow preference (off: gain 0).
// `robot` is the nominal model with the profile applied.
void applyMethodProfile(const MethodProfile& p, SimConfig& sim, const RobotModel& robot);

struct SimTrialResult {
  GraspResult result;
  Eigen::Vector3d object_truth = Eigen::Vector3d::Zero();  // axis base on the table
  Eigen::Vector3d model_error_m = Eigen::Vector3d::Zero();
  double true_final_error_m = -1;  // |true grasp centre - object axis| horizontally at closing
  double wall_s = 0;
  double perception_ms_median = 0;
  std::string first_touch;  // which arm body touched the object first, and when (before closing)
};

SimTrialResult runSimTrial(const SimTrialOptions& o, const std::function<void(const StepRecord&)>& on_step = {},
                           const std::function<void(const std::string&, const cv::Mat&)>& on_image = {},
                           const std::function<void(const Snapshot&)>& on_snapshot = {});

}  // namespace vsgrasp
