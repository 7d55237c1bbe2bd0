// `vsgrasp session`: consecutive grasps in one simulated world whose camera-arm model
// error stays for the whole session, with the online camera-arm calibration
// (grasp/blocks/camera_arm_calibration.h) learning it from the VGG trials.
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "command_registry.h"
#include "sim_options.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/experiments/sim_trial.h"
#include "vsgrasp/grasp/blocks/camera_arm_calibration.h"
#include "vsgrasp/grasp/method_profile.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;

struct SessionOptions : CommonOptions {
  int trials = 12;
  std::string world = "harsh", method = "vgg", calibration = "online", out = "vsgrasp_session";
  std::string profile = kDefaultProfile;
  double model_error_mm = 40, model_error_rot_deg = 2;
  std::vector<std::string> bumps;  // TRIAL:MM
  std::uint64_t seed = 1;
  bool quiet = false;
};

struct Bump {
  int trial = 0;
  double mm = 0;
};

Bump parseBump(const std::string& s) {
  const auto colon = s.find(':');
  Bump b;
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    std::size_t used = 0;
    b.trial = std::stoi(s.substr(0, colon), &used);
    if (used != colon) throw std::invalid_argument("trial");
    const std::string mm = s.substr(colon + 1);
    b.mm = std::stod(mm, &used);
    if (used != mm.size()) throw std::invalid_argument("mm");
  } catch (const std::exception&) {
    throw Error("--bump " + s + ": expected TRIAL:MM, e.g. 6:20");
  }
  if (b.trial < 1) throw Error("--bump " + s + ": TRIAL must be >= 1");
  if (!(b.mm >= 0 && b.mm <= 500)) throw Error("--bump " + s + ": MM must be in [0, 500]");
  return b;
}

// The estimate against the truth (simulation only): parameter errors, the error where the
// grasps are, and the 6-D Mahalanobis distance of the error under the reported covariance.
nlohmann::json estimateErrors(const CalibrationEstimate& e, const Eigen::Isometry3d& truth) {
  const Eigen::Vector3d c = e.centre_m, w = e.workspace_m;
  const Eigen::Vector3d t_true = truth * c - c;
  const Eigen::AngleAxisd turn(e.transform().linear() * truth.linear().transpose());
  const Eigen::AngleAxisd true_turn(truth.linear());
  Eigen::Matrix<double, 6, 1> d;
  d << e.translation_m - t_true, e.rotation_rad - true_turn.angle() * true_turn.axis();
  nlohmann::json j;
  j["calibration_error_mm"] = 1000 * (e.translation_m - t_true).norm();
  j["calibration_error_deg"] = std::abs(turn.angle()) / kDeg;
  j["calibration_std_mm"] = 1000 * e.translationStd_m();
  j["calibration_std_deg"] = e.rotationStd_rad() / kDeg;
  j["calibration_error_workspace_mm"] = 1000 * (e.transform() * w - truth * w).norm();
  j["calibration_std_workspace_mm"] = 1000 * e.workspaceStd_m();
  j["calibration_mahalanobis"] = std::sqrt(d.dot(e.covariance.ldlt().solve(d)));
  return j;
}

nlohmann::json noEstimate() {
  nlohmann::json j;
  for (const char* k : {"calibration_error_mm", "calibration_error_deg", "calibration_std_mm", "calibration_std_deg",
                        "calibration_error_workspace_mm", "calibration_std_workspace_mm", "calibration_mahalanobis"})
    j[k] = nullptr;
  return j;
}

struct Session {
  const SessionOptions& o;
  GraspMethod method;
  PanTiltGeometry truth, model;  // the simulated mount, and the controller's (robot.yaml with the error)
  CameraArmCalibration calib;
  bool learn = false, use = false;
  std::vector<Bump> bumps;
  nlohmann::json trials = nlohmann::json::array();

  Session(const SessionOptions& opt, const RobotModel& robot, CalibrationParams p)
      : o(opt), method(parseGraspMethod(opt.method)), calib(std::move(p), robot.pan_tilt.pan_axis_in_base) {}
  void runTrial(int k, const Eigen::Vector3d& error, const Eigen::Vector3d& turn, Eigen::Vector3d& moved);
};

void Session::runTrial(int k, const Eigen::Vector3d& error, const Eigen::Vector3d& turn, Eigen::Vector3d& moved) {
  for (const Bump& b : bumps)
    if (b.trial == k) {
      std::mt19937_64 rng(o.seed * 7349 + std::uint64_t(k));
      const Eigen::Vector3d v = randomModelError(b.mm / 1000, rng);
      moved += v;
      if (!o.quiet && !o.json)
        std::printf("trial %d: the camera mount moved by %.0f mm (%.1f, %.1f, %.1f) mm\n", k, b.mm, 1000 * v.x(),
                    1000 * v.y(), 1000 * v.z());
    }
  SimTrialOptions t;
  t.object = o.object, t.world = o.world, t.method = method, t.config_dir = o.config_dir, t.profile = o.profile;
  t.seed = o.seed * 1000 + std::uint64_t(k);
  t.model_error_vector_m = error, t.model_error_turn_rad = turn, t.camera_moved_m = moved;
  if (use) t.calibration = calib.correction();
  const bool used = use && calib.trusted();
  int samples = 0;
  const SimTrialResult r = runSimTrial(t, [&](const StepRecord& s) {
    if (learn && s.calibration_sample) calib.add(*s.calibration_sample), ++samples;
  });
  if (r.result.outcome == Outcome::Error) throw Error("trial " + std::to_string(k) + ": " + r.result.error);
  std::string message;
  if (learn) message = calib.endRun().message;
  PanTiltGeometry moved_truth = truth;
  moved_truth.pan_axis_in_base += moved;
  const Eigen::Isometry3d true_error = modelErrorTransform(moved_truth, model);
  nlohmann::json j = calib.estimate() ? estimateErrors(*calib.estimate(), true_error) : noEstimate();
  j["trial"] = k, j["seed"] = t.seed;
  j["outcome"] = toString(r.result.outcome), j["success"] = isSuccess(r.result.outcome);
  j["task_time_s"] = r.result.time_s, j["corrections"] = r.result.corrections;
  j["calibration_used"] = used, j["calibration_samples"] = samples;
  j["calibration_trusted_after"] = calib.trusted();
  if (!message.empty()) j["calibration_message"] = message;
  trials.push_back(j);
  if (!o.quiet && !o.json) {
    std::printf("trial %d/%d: %s (%s), %.2f s, %d corrections, calibration %s\n", k, o.trials,
                toString(r.result.outcome), isSuccess(r.result.outcome) ? "success" : "failure", r.result.time_s,
                r.result.corrections, used ? "used" : "not used");
    if (!message.empty()) std::printf("  %s\n", message.c_str());
    if (calib.estimate())
      std::printf("  against the truth: %.1f mm, %.2f deg at the mount; %.1f mm at the workspace\n",
                  j["calibration_error_mm"].get<double>(), j["calibration_error_deg"].get<double>(),
                  j["calibration_error_workspace_mm"].get<double>());
    std::fflush(stdout);
  }
}

int runSession(const SessionOptions& o) {
  if (o.trials < 1 || o.trials > 10000) throw Error("--trials: must be in [1, 10000]");
  if (!(o.model_error_rot_deg >= 0 && o.model_error_rot_deg <= 30))
    throw Error("--model-error-rot: must be in [0, 30] deg");
  worldFile(o.config_dir, o.world);
  loadMethodProfile(o.profile, o.config_dir);
  loadObjectCatalog(o.config_dir + "/objects.yaml").find(o.object);
  const RobotModel robot = loadRobotModel(o.config_dir + "/robot.yaml");
  Session s(o, robot, loadCalibrationParams(o.config_dir));
  for (const std::string& b : o.bumps) s.bumps.push_back(parseBump(b));
  const bool file = o.calibration != "online" && o.calibration != "none";
  if (file) {
    s.calib.startFrom(loadCalibration(o.calibration));
  }
  s.learn = o.calibration == "online" || (file && s.method == GraspMethod::VGG);
  s.use = o.calibration != "none";
  fs::create_directories(o.out);
  const Eigen::Vector3d error = trialModelError(o.model_error_mm / 1000, o.seed);
  const Eigen::Vector3d turn = randomModelTurn(o.model_error_rot_deg * kDeg, o.seed);
  s.truth = robot.pan_tilt;
  s.model = withModelError(robot.pan_tilt, error, turn);
  if (!o.quiet && !o.json)
    std::printf("session: %d %s trials, %s world, model error %.0f mm and %.1f deg, calibration %s, seed %llu\n",
                o.trials, toString(s.method), o.world.c_str(), o.model_error_mm, o.model_error_rot_deg,
                o.calibration.c_str(), (unsigned long long)o.seed);
  Eigen::Vector3d moved = Eigen::Vector3d::Zero();
  for (int k = 1; k <= o.trials; ++k) s.runTrial(k, error, turn, moved);
  nlohmann::json j;
  j["trials"] = s.trials;
  j["model_error_mm"] = o.model_error_mm, j["model_error_deg"] = o.model_error_rot_deg;
  j["method"] = o.method, j["calibration"] = o.calibration, j["world"] = o.world, j["seed"] = o.seed;
  writeFileAtomically(o.out + "/session.json", j.dump(2) + "\n");
  if (s.learn && s.calib.estimate()) saveCalibration(o.out + "/calibration.yaml", *s.calib.estimate());
  if (o.json) {
    printJson(j);
  } else if (!o.quiet) {
    int ok = 0;
    for (const auto& t : s.trials) ok += t["success"].get<bool>();
    std::printf("session: %d/%d lifted; wrote %s/session.json%s\n", ok, o.trials, o.out.c_str(),
                s.learn && s.calib.estimate() ? " and calibration.yaml" : "");
  }
  return 0;
}

}  // namespace

const CommandRegistration kSessionCommand{
    {"session", "Consecutive grasps in one simulated world, with the online camera-arm calibration",
     kConfigDir | kJson | kObject,
     "print one JSON object: trials (outcome, success, task_time_s, corrections, calibration_error_mm/_deg, "
     "calibration_std_mm/_deg, ...), model_error_mm, model_error_deg"},
    [](CLI::App& cmd) -> CommonOptions* {
      auto o = std::make_shared<SessionOptions>();
      cmd.add_option("--trials", o->trials, "consecutive grasps, each with a new placement")->capture_default_str();
      addMethodOption(cmd, o->method);
      cmd.add_option("--calibration", o->calibration,
                     "online (learn from the VGG trials, use once trusted) | none | FILE (start from a calibration "
                     "file; nvgg only uses it)")
          ->capture_default_str();
      addModelErrorOption(cmd, o->model_error_mm,
                          "mm, camera-arm translation error of the model, fixed for the session");
      cmd.add_option("--model-error-rot", o->model_error_rot_deg,
                     "deg, [0, 30], the model's camera mount turned by this about an axis drawn from the seed")
          ->capture_default_str();
      cmd.add_option("--bump", o->bumps, "TRIAL:MM, the camera mount moves by MM mm (random direction) before TRIAL");
      cmd.add_option("--seed", o->seed, "session seed: model error, bumps; trial k uses seed*1000+k")
          ->capture_default_str();
      cmd.add_option("--world", o->world, kWorldHelp)->capture_default_str();
      cmd.add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
      cmd.add_option("--out", o->out, "output folder: session.json, calibration.yaml")->capture_default_str();
      cmd.add_flag("--quiet", o->quiet, "no progress lines");
      cmd.callback([o] {
        const int rc = runSession(*o);
        if (rc != 0) throw CLI::RuntimeError(rc);
      });
      return o.get();
    }};

}  // namespace vsgrasp::cli
