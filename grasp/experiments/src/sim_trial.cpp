#include "vsgrasp/experiments/sim_trial.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/experiments/campaign.h"
#include "vsgrasp/grasp/blocks/approach_plan.h"
#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/sim_cell.h"
#include "vsgrasp/sim/sim_clock.h"

namespace fs = std::filesystem;

namespace vsgrasp {

void applyMethodProfile(const MethodProfile& p, SimConfig& sim, const RobotModel& robot) {
  sim.pan_axis_m = p.pan_axis_in_base_m;
  if (p.home_facing_placement) {
    const Eigen::Vector3d centre(sim.placement_centre_m.x(), sim.placement_centre_m.y(), sim.table_height_m);
    const Eigen::Vector2d home = panTiltLookingAt(robot.pan_tilt, centre);
    sim.pan_home_rad = home.x(), sim.tilt_home_rad = home.y();
  }
  if (!p.elbow_preference) sim.arm_motion.elbow_preference_gain = 0;
}

ReferenceDatabase simulatedTrialDatabase(const SimTrialOptions& o) {
  const std::string cfg_dir = o.config_dir.empty() ? defaultConfigDir() : o.config_dir;
  SimDatabaseOptions dbo;
  dbo.config_dir = cfg_dir;
  dbo.cache_dir = o.cache_dir;
  dbo.profile = o.profile;
  // sim.yaml database_all_objects: the paper's five-object database, else the target's references only.
  return loadSimConfig(cfg_dir, o.world).database_all_objects
             ? simulatedDatabaseOfAllObjects(dbo)
             : simulatedReferenceDatabase(loadObjectCatalog(cfg_dir + "/objects.yaml").nameOr(o.object), dbo);
}

SimTrialRig::SimTrialRig(const SimTrialOptions& o, bool measured_compute) {
  const std::string cfg_dir = o.config_dir.empty() ? defaultConfigDir() : o.config_dir;
  const ObjectCatalog objects = loadObjectCatalog(cfg_dir + "/objects.yaml");
  const std::string target = objects.nameOr(o.object);
  inputs = loadGraspTaskInputs(cfg_dir, o.profile, target, o.method, o.seed);
  inputs.model_error_m = o.model_error_vector_m ? *o.model_error_vector_m : trialModelError(o.model_error_m, o.seed);
  inputs.model_error_turn_rad = o.model_error_turn_rad;
  inputs.calibration = o.calibration;
  sim = loadSimConfig(cfg_dir, o.world);
  applyMethodProfile(loadMethodProfile(o.profile, cfg_dir), sim, inputs.robot);
  if (o.camera_moved_m.norm() > 0) sim.pan_axis_m = *sim.pan_axis_m + o.camera_moved_m;
  sim.arm_error.seed += o.seed;
  cell = std::make_unique<SimCell>(sim, objects, o.seed);
  object_truth = cell->placeObject(target);
  checkDistractors(o.distractors, objects);
  if (o.distractors > 0) {
    std::vector<std::string> others;
    for (const ObjectSpec& s : objects.objects)
      if (s.name != target) others.push_back(s.name);
    std::mt19937_64 pick(o.seed * 104729 + 3);  // which ones: the trial's seed, apart from the placement's draws
    std::shuffle(others.begin(), others.end(), pick);
    others.resize(std::size_t(o.distractors));
    const std::vector<Eigen::Vector3d> at = cell->placeDistractors(others, object_truth);
    for (std::size_t i = 0; i < others.size(); ++i) distractors.push_back({others[i], at[i]});
  }
  cell->world().step(50);  // settle on the table
  arm = std::make_unique<SimArm>(cell->world(), sim.arm_error, sim.arm_motion);
  arm->reset(sim.arm_home_rad);
  pan_tilt = std::make_unique<SimPanTilt>(cell->world(), sim.pan_tilt_max_speed_rad_s);
  SimTimeParams time = sim.time;
  if (!measured_compute && time.compute == ComputeTime::measured)
    time.compute = ComputeTime::free, time.compute_source = "the caller (it paces the simulation itself)";
  clock = std::make_unique<SimClock>(cell->world(), time);
  arm->setClock(clock.get());
  pan_tilt->setClock(clock.get());
  camera = std::make_unique<SimCamera>(*cell, clock.get());
  referee = std::make_unique<SimReferee>(*cell, target, loadWorldJudge(cfg_dir, o.world));
}

SimTrialRig::~SimTrialRig() = default;

double SimTrialRig::graspCentreError_m() const {
  // How far the real grasp centre is from where the plan puts it for the real
  // object (horizontal), for the report: the plan holds the axis (radius + palm
  // clearance) along the fingers, not at the grasp centre, by design.
  const Eigen::Vector3d centre_G = graspCentreInGripper(inputs.robot.gripper);
  const Eigen::Vector3d axis = referee->objectPosition();
  const Eigen::Vector3d wanted =
      graspPose(axis, axis.z(), inputs.object.diameter_m / 2, inputs.config, inputs.robot.gripper) * centre_G;
  return (arm->truePose() * centre_G - wanted).head<2>().norm();
}

namespace {
// The element at n / 2 in order (the upper of the two middle ones); v not empty.
double upperMedian(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}
}  // namespace

SimTrialResult runSimTrial(const SimTrialOptions& o, const std::function<void(const StepRecord&)>& on_step,
                           const std::function<void(const std::string&, const cv::Mat&)>& on_image,
                           const std::function<void(const Snapshot&)>& on_snapshot) {
  const auto wall0 = std::chrono::steady_clock::now();
  ReferenceDatabase db = simulatedTrialDatabase(o);
  SimTrialRig rig(o);
  SimTrialResult out;
  out.object_truth = rig.object_truth;
  out.distractors = rig.distractors;
  out.model_error_m = rig.inputs.model_error_m;
  SimDrivers drivers{rig.camera.get(), rig.arm.get(), rig.pan_tilt.get()};
  const Eigen::Vector3d centre_G = graspCentreInGripper(rig.inputs.robot.gripper);
  const FaultSpec faults = parseFaultSpec(o.faults ? *o.faults : rig.inputs.config.faults);
  out.faults = toString(faults);
  std::unique_ptr<FaultInjector> injector;
  if (!faults.empty()) {
    SimArm& arm = *rig.arm;
    injector = std::make_unique<FaultInjector>(
        faults, o.seed, *rig.camera, *rig.arm, *rig.pan_tilt,
        [&arm, centre_G]() -> std::optional<Eigen::Vector3d> { return arm.truePose() * centre_G; });
    drivers = {&injector->camera(), &injector->arm(), &injector->panTilt()};
  }
  if (o.decorate_drivers) drivers = o.decorate_drivers(drivers, *rig.cell);
  GraspTask task(rig.inputs, std::move(db));
  std::vector<double> perception_ms;
  task.on_step = [&](const StepRecord& step) {
    StepRecord s = step;
    s.true_gripper = rig.arm->truePose() * centre_G;
    s.true_object = rig.referee->objectPosition();
    if (s.perception_ms > 0) perception_ms.push_back(s.perception_ms);
    if (s.phase == Phase::Approach) out.true_final_error_m = rig.graspCentreError_m();
    if (on_step) on_step(s);
  };
  task.on_image = on_image;
  task.on_snapshot = on_snapshot;
  out.result = task.run(*drivers.camera, *drivers.arm, *drivers.pan_tilt, *rig.referee);
  if (injector) out.faults_injected = injector->counts();
  out.first_touch = rig.referee->firstTouch();
  if (!perception_ms.empty()) out.perception_ms_median = upperMedian(perception_ms);
  out.frames_exposed = rig.camera->framesExposed();
  {
    const SimTimeParams& tp = rig.clock->params();
    out.compute = toString(tp.compute), out.compute_source = tp.compute_source;
    out.camera_latency_s = tp.camera_latency_s, out.compute_scale = tp.compute_scale;
    const std::vector<double>& steps = rig.clock->steps_s();
    if (!steps.empty()) {
      out.compute_ms_max = 1000 * *std::max_element(steps.begin(), steps.end());
      out.compute_ms_median = 1000 * upperMedian(steps);
    }
  }
  out.wall_s = msSince(wall0) / 1000;
  return out;
}

}  // namespace vsgrasp
