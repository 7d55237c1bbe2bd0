#pragma once
// One grasp trial on the MuJoCo work cell: the reference database of the
// simulated object (sim_database.h), the cell with a fresh placement, the
// simulated drivers, the referee (sim_referee.h), the task. This layer sits
// above both the controller (grasp/) and the simulation (drivers/sim).
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/rgbd_camera.h"
#include "vsgrasp/experiments/sim_database.h"
#include "vsgrasp/experiments/sim_referee.h"
#include "vsgrasp/grasp/fault_injection.h"
#include "vsgrasp/grasp/grasp_task.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/sim/sim_config.h"

namespace vsgrasp {

class SimCell;

// The drivers a simulated trial hands to the task. A decorator may put
// wrappers of its own in their place (tests inject faults this way:
// tests/sim/fault_drivers.h); the wrappers must outlive the trial. Faults of a
// SPEC (SimTrialOptions::faults) wrap the simulated drivers first; the decorator
// gets those.
struct SimDrivers {
  RgbdCamera* camera = nullptr;
  Arm* arm = nullptr;
  PanTilt* pan_tilt = nullptr;
};
using SimDriverDecorator = std::function<SimDrivers(const SimDrivers& sim, SimCell& cell)>;

struct SimTrialOptions {
  std::string object;           // empty: objects.yaml default_object
  std::string world = "harsh";  // configs/worlds/NAME.yaml, or a path to a world file
  GraspMethod method = GraspMethod::VGG;
  double model_error_m = 0;  // length of the random vector added to the camera-arm transform
  // Set: this vector instead of the drawn one (a session's model error, fixed for all its trials).
  std::optional<Eigen::Vector3d> model_error_vector_m;
  Eigen::Vector3d model_error_turn_rad = Eigen::Vector3d::Zero();  // the model's mount turned (rotation vector)
  Eigen::Isometry3d calibration = Eigen::Isometry3d::Identity();   // GraspTaskInputs::calibration
  // The simulated camera mount moved by this from where robot.yaml (and the profile) put it: a
  // bumped camera. The controller's model does not know.
  Eigen::Vector3d camera_moved_m = Eigen::Vector3d::Zero();
  std::uint64_t seed = 1;
  int distractors = 0;     // other objects of the set on the table (beyond the paper), 0..4
  std::string config_dir;  // empty: defaultConfigDir()
  std::string cache_dir;
  SimDriverDecorator decorate_drivers;    // empty: the simulated drivers as they are
  std::string profile = kDefaultProfile;  // method profile: a name (configs/profiles/NAME.yaml) or a path
  // Fault injection SPEC (vsgrasp/grasp/fault_injection.h), seeded from `seed`; unset: grasp.yaml's
  // `faults`. The nan_patch faults blank the depth around the true grasp centre.
  std::optional<std::string> faults;
};

// A method profile's simulation parts: the mount (sim.pan_axis_m), the pan-tilt home
// (sim.yaml's, or, camera.home facing_placement, the pan and tilt of `robot`'s mount
// pointing at the placement centre on the table) and the elbow preference (off: gain 0).
// `robot` is the nominal model with the profile applied.
void applyMethodProfile(const MethodProfile& p, SimConfig& sim, const RobotModel& robot);

// The database a trial of `o` uses (the world's database_all_objects: all five objects, else the target's).
ReferenceDatabase simulatedTrialDatabase(const SimTrialOptions& o);

class SimArm;
class SimPanTilt;
class SimCamera;
class SimClock;
// Everything of one simulated trial but the task, set up as runSimTrial does from the
// same options (the same seed gives the same placement, arm error and model error):
// the simulated robot behind `vsgrasp ros-sim` as behind runSimTrial.
// The drivers share the world's clock (its camera latency and compute, sim_clock.h).
// `measured_compute` false: compute free whatever the world says, for callers that pace
// the simulation themselves (ros-sim: lockstep with the bridge, or real time; bench soak).
struct SimTrialRig {
  explicit SimTrialRig(const SimTrialOptions& o, bool measured_compute = true);
  ~SimTrialRig();
  GraspTaskInputs inputs;  // what the task gets, the drawn model error included
  SimConfig sim;
  std::unique_ptr<SimCell> cell;
  std::unique_ptr<SimClock> clock;
  std::unique_ptr<SimArm> arm;
  std::unique_ptr<SimPanTilt> pan_tilt;
  std::unique_ptr<SimCamera> camera;
  std::unique_ptr<SimReferee> referee;
  Eigen::Vector3d object_truth = Eigen::Vector3d::Zero();
  std::vector<std::pair<std::string, Eigen::Vector3d>> distractors;
  // |true grasp centre - where the plan puts it for the true object|, horizontal (m).
  double graspCentreError_m() const;
};

struct SimTrialResult {
  GraspResult result;
  Eigen::Vector3d object_truth = Eigen::Vector3d::Zero();  // axis base on the table
  Eigen::Vector3d model_error_m = Eigen::Vector3d::Zero();
  double true_final_error_m = -1;  // |true grasp centre - the planned one for the true object|, horizontal, at closing
  double wall_s = 0;
  double perception_ms_median = 0;
  // The world's time (sim_clock.h): its compute mode, and with compute measured the
  // controller's time per driver call, median and largest (ms, scaled); frames exposed.
  std::string compute, compute_source;  // "free" | "measured", and the file and field (or variable) that set it
  double camera_latency_s = 0, compute_scale = 1;
  double compute_ms_median = 0, compute_ms_max = 0;
  int frames_exposed = 0;
  std::string first_touch;  // which arm body touched the object first, and when (before closing)
  std::vector<std::pair<std::string, Eigen::Vector3d>> distractors;  // name, base on the table
  std::string faults;                                                // the SPEC applied (canonical, "" none)
  FaultCounts faults_injected;                                       // what its wrappers did
};

SimTrialResult runSimTrial(const SimTrialOptions& o, const std::function<void(const StepRecord&)>& on_step = {},
                           const std::function<void(const std::string&, const cv::Mat&)>& on_image = {},
                           const std::function<void(const Snapshot&)>& on_snapshot = {});

}  // namespace vsgrasp
