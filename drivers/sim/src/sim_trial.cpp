#include "vsgrasp/sim/sim_trial.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "vsgrasp/clouds/camera_mount.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/grasp/blocks/approach_plan.h"
#include "vsgrasp/grasp/campaign.h"
#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/sim_cell.h"

namespace fs = std::filesystem;

namespace vsgrasp {

SimReferee::SimReferee(SimCell& cell, const std::string& object)
    : cell_(cell),
      judge_(cell.config().judge),
      body_(cell.world().bodyId(object)),
      left_(cell.world().bodyId("finger_left")),
      right_(cell.world().bodyId("finger_right")),
      hand_(cell.world().bodyId("hand")),
      arm_root_(cell.world().bodyId("arm_base")) {
  judge_.start(observe());
}

Eigen::Vector3d SimReferee::objectPosition() const {
  const double* p = cell_.world().data()->xpos + 3 * body_;
  return {p[0], p[1], p[2]};
}

void SimReferee::onFrame() { judge_.observe(observe()); }

JudgeObservation SimReferee::observe() const {
  const mjModel* m = cell_.world().model();
  const mjData* d = cell_.world().data();
  JudgeObservation o;
  o.t_s = d->time;
  o.object_position = objectPosition();
  const double* q = d->xquat + 4 * body_;
  o.object_orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  const auto in_gripper = [&](int b) {
    for (; b > 0; b = m->body_parentid[b])
      if (b == hand_) return true;
    return false;
  };
  for (int i = 0; i < d->ncon; ++i) {
    const int b1 = m->geom_bodyid[d->contact[i].geom1], b2 = m->geom_bodyid[d->contact[i].geom2];
    const int other = b1 == body_ ? b2 : b2 == body_ ? b1 : -1;
    if (other < 0 || m->body_rootid[other] != arm_root_) continue;
    const bool gripper = in_gripper(other);
    o.gripper_contact = o.gripper_contact || gripper;
    o.arm_contact = o.arm_contact || !gripper;
    o.left_finger_contact = o.left_finger_contact || other == left_;
    o.right_finger_contact = o.right_finger_contact || other == right_;
    if (o.toucher.empty() || gripper) o.toucher = mj_id2name(m, mjOBJ_BODY, other);
  }
  return o;
}

std::string defaultCacheDir() {
  if (const char* c = std::getenv("VSGRASP_CACHE_DIR"); c && *c) return c;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/vsgrasp";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/vsgrasp";
  return (fs::temp_directory_path() / "vsgrasp-cache").string();
}

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw Error(p.string() + ": cannot read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// FNV-1a: stable across runs and machines (std::hash is not guaranteed to be).
std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace

void applyMethodProfile(const MethodProfile& p, SimConfig& sim, const RobotModel& robot) {
  sim.pan_axis_m = p.pan_axis_in_base_m;
  if (p.home_facing_placement) {
    const Eigen::Vector3d centre(sim.placement_centre_m.x(), sim.placement_centre_m.y(), sim.table_height_m);
    const Eigen::Vector2d home = panTiltLookingAt(robot.pan_tilt, centre);
    sim.pan_home_rad = home.x(), sim.tilt_home_rad = home.y();
  }
  if (!p.elbow_preference) sim.arm_motion.elbow_preference_gain = 0;
}

ReferenceDatabase simulatedReferenceDatabase(const std::string& name, const SimDatabaseOptions& o,
                                             std::string* cache_file, bool* was_cached) {
  const std::string cfg_dir = o.config_dir.empty() ? defaultConfigDir() : o.config_dir;
  const ObjectCatalog objects = loadObjectCatalog(cfg_dir + "/objects.yaml");
  const ObjectSpec& object = objects.find(name);
  SimConfig sim = loadSimConfig(cfg_dir);
  const SimConfig yaml = sim;
  RobotModel robot = loadRobotModel(cfg_dir + "/robot.yaml");
  const Eigen::Vector3d scene_mount = robot.pan_tilt.pan_axis_in_base;
  GraspConfig unused;
  const MethodProfile profile = loadMethodProfile(o.profile, cfg_dir);
  applyMethodProfile(profile, unused, robot);
  applyMethodProfile(profile, sim, robot);
  const DetectorParams p = loadDetectorParams(cfg_dir + "/perception.yaml");
  // Everything the references depend on goes into the key; a moved camera too (the
  // configs' own mount keeps the key it always had).
  std::string key = "vsgrasp-sim-db-v1 " + name + " " + std::to_string(o.frames) + " " + std::to_string(o.seed);
  if (*sim.pan_axis_m != scene_mount || sim.pan_home_rad != yaml.pan_home_rad || sim.tilt_home_rad != yaml.tilt_home_rad) {
    char mount[160];
    std::snprintf(mount, sizeof mount, " mount %.17g %.17g %.17g home %.17g %.17g", sim.pan_axis_m->x(),
                  sim.pan_axis_m->y(), sim.pan_axis_m->z(), sim.pan_home_rad, sim.tilt_home_rad);
    key += mount;
  }
  std::uint64_t h = fnv1a(key);
  h = fnv1a(slurp(sim.scene_path), h);
  for (const auto& f : {"sim.yaml", "perception.yaml", "camera_profiles.yaml", "objects.yaml"}) h = fnv1a(slurp(fs::path(cfg_dir) / f), h);
  const fs::path assets = fs::path(sim.scene_path).parent_path() / "assets";
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(assets, ec)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) h = fnv1a(f.filename().string() + slurp(f), h);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", (unsigned long long)h);
  const fs::path dir = o.cache_dir.empty() ? defaultCacheDir() : o.cache_dir;
  const fs::path file = dir / (name + "-" + hex + ".vsdb");
  if (cache_file) *cache_file = file.string();
  if (fs::is_regular_file(file, ec)) {
    try {
      ReferenceDatabase db = ReferenceDatabase::load(file.string());
      if (was_cached) *was_cached = true;
      return db;
    } catch (const Error& e) {  // a damaged cache entry is rebuilt, not trusted
      if (!o.quiet) std::fprintf(stderr, "%s: unreadable cached database (%s); rebuilding\n", file.c_str(), e.what());
    }
  }
  if (was_cached) *was_cached = false;
  if (!o.quiet)
    std::fprintf(stderr, "building the reference database of %s from %d simulated frames (cached in %s)\n",
                 name.c_str(), o.frames, dir.c_str());
  SimCell cell(sim, objects, o.seed);
  RoiExtractor rois(p.roi);
  auto features = makeFeatureDetector(p.features);
  ReferenceDatabase db;
  db.object = object.name;
  db.feature_params = p.features;
  for (int i = 0; i < o.frames; ++i) {
    cell.placeObject(object.name);  // moved around the grasping area, as in the paper
    cell.world().step(25);
    auto ref = makeReference(cell.grab(), object, rois, *features, p.roi_margin_px);
    if (ref && ref->features.keypoints.size() >= 4) {
      ref->source = "sim frame " + std::to_string(i);
      db.references.push_back(std::move(*ref));
    }
  }
  if (db.references.empty())
    throw Error("simulated database of '" + name + "': no frame gave a reference (" + std::to_string(o.frames) + " frames)");
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the cache folder: " + ec.message());
  db.save(file.string());
  return db;
}

ReferenceDatabase simulatedDatabaseOfAllObjects(const SimDatabaseOptions& o, int* built) {
  const std::string cfg_dir = o.config_dir.empty() ? defaultConfigDir() : o.config_dir;
  const ObjectCatalog objects = loadObjectCatalog(cfg_dir + "/objects.yaml");
  ReferenceDatabase all;
  if (built) *built = 0;
  for (std::size_t i = 0; i < objects.objects.size(); ++i) {
    SimDatabaseOptions oi = o;
    oi.seed = o.seed + i;  // the first object's references are those of a one-object database
    bool cached = true;
    all.add(simulatedReferenceDatabase(objects.objects[i].name, oi, nullptr, &cached));
    if (built && !cached) ++*built;
  }
  return all;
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

SimTrialRig::SimTrialRig(const SimTrialOptions& o) {
  const std::string cfg_dir = o.config_dir.empty() ? defaultConfigDir() : o.config_dir;
  const ObjectCatalog objects = loadObjectCatalog(cfg_dir + "/objects.yaml");
  const std::string target = objects.nameOr(o.object);
  inputs = loadGraspTaskInputs(cfg_dir, o.profile, target, o.method, o.seed);
  inputs.model_error_m = trialModelError(o.model_error_m, o.seed);
  sim = loadSimConfig(cfg_dir, o.world);
  applyMethodProfile(loadMethodProfile(o.profile, cfg_dir), sim, inputs.robot);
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
  camera = std::make_unique<SimCamera>(*cell);
  referee = std::make_unique<SimReferee>(*cell, target);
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
    injector = std::make_unique<FaultInjector>(faults, o.seed, *rig.camera, *rig.arm, *rig.pan_tilt,
                                               [&arm, centre_G]() -> std::optional<Eigen::Vector3d> {
                                                 return arm.truePose() * centre_G;
                                               });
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
  if (!perception_ms.empty()) {
    std::nth_element(perception_ms.begin(), perception_ms.begin() + perception_ms.size() / 2, perception_ms.end());
    out.perception_ms_median = perception_ms[perception_ms.size() / 2];
  }
  out.wall_s = msSince(wall0) / 1000;
  return out;
}

}  // namespace vsgrasp
