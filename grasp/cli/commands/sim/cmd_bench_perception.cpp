// `vsgrasp bench perception`: the per-frame perception load of the grasp loop
// on one thread — organised cloud, ROIs + SURF on ROIs + reference database
// (object detection) and gripper tracking (finger spaces E1/E2, flood fill,
// Kalman update) — on simulated frames with the object and the open gripper
// both in view, as during the approach. Target: median <= 16 ms, so that the
// loop keeps up with the 30 Hz camera.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "bench_stats.h"
#include "command_registry.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/experiments/sim_trial.h"
#include "vsgrasp/perception/gripper_tracker.h"
#include "vsgrasp/perception/object_detector.h"
#include "vsgrasp/sim/sim_cell.h"
#include "vsgrasp/sim/sim_config.h"

namespace vsgrasp::cli {

namespace {

struct BenchPerceptionOptions : CommonOptions {
  int placements = 5, frames = 20, warmup = 3;
  double target_ms = 16;
};

struct Stage {
  const char* name;
  std::vector<double> ms;
};

// The stages' times and counts over all placements.
struct PerceptionFigures {
  Stage cloud{"organised cloud", {}}, detect{"object detection (ROIs + SURF + database)", {}},
      gripper{"gripper tracking (E1/E2 + flood fill + Kalman)", {}}, total{"total", {}};
  std::vector<double> rois_per_frame;
  int frames_with_detection = 0, frames_with_gripper = 0;
};

// What every placement shares.
struct Setup {
  ObjectCatalog objects;
  ObjectSpec object;
  RobotModel robot;
  GraspConfig grasp;
  DetectorParams dp;
  GripperTrackerParams gp;
  ReferenceDatabase db;
  Eigen::Vector3d centre_G;
};

// The open gripper at the approach's first stop (pre-grasp distance behind and above the
// grasp pose): object and fingers both in view and apart, so both detectors do full work.
// Near the base that stop can be out of reach: then the nearer stops, as the task does.
Eigen::Isometry3d placeGripper(const Setup& u, const Eigen::Vector3d& truth, SimArm& arm) {
  const double centre_z = truth.z() + u.grasp.grasp_height_fraction * u.object.height_m;
  const Eigen::Isometry3d grasp_pose = graspPose(truth, centre_z, u.object.diameter_m / 2, u.grasp, u.robot.gripper);
  Eigen::Isometry3d pose;
  arm.commandGripper(u.robot.gripper.max_opening_m);
  for (double fraction : {1.0, 0.66, 0.33}) {
    pose = grasp_pose;
    pose.translation() += pose.linear().col(2) * (u.grasp.pre_grasp_distance_m * fraction);
    pose.translation().z() += u.grasp.pre_grasp_height_m * fraction;
    try {
      arm.commandPose(pose);
      break;
    } catch (const Error&) {
      if (fraction < 0.5) throw;
    }
  }
  return pose;
}

void benchPlacement(const BenchPerceptionOptions& o, const Setup& u, int s, PerceptionFigures& fig) {
  SimConfig sim = loadSimConfig(o.config_dir);
  SimCell cell(sim, u.objects, std::uint64_t(s));
  const Eigen::Vector3d truth = cell.placeObject(o.object);
  cell.world().step(50);
  SimArm arm(cell.world(), sim.arm_error, sim.arm_motion);
  arm.reset(sim.arm_home_rad);
  SimPanTilt pan_tilt(cell.world(), sim.pan_tilt_max_speed_rad_s);
  SimCamera camera(cell);
  const Eigen::Isometry3d pose = placeGripper(u, truth, arm);
  const Eigen::Vector2d look = panTiltLookingAt(u.robot.pan_tilt, pose * u.centre_G);
  pan_tilt.command(look.x(), look.y());
  for (int i = 0; i < 30 * 20 && (arm.state().moving || i < 30); ++i) camera.grab();
  ObjectDetector detector(u.dp, u.object, u.db, std::uint64_t(s));
  GripperDetector finger_detector(u.gp, u.robot.gripper);
  PointKalmanFilter kalman(u.gp);
  // The first frames of a placement pay for first-touch allocations (page faults, the
  // detector's buffers): run them untimed, as any steady-state loop would have.
  for (int i = 0; i < o.warmup + o.frames; ++i) {
    const bool timed = i >= o.warmup;
    RgbdFrame f = camera.grab();
    const Eigen::Vector2d pt = pan_tilt.measured();
    f.T_base_camera = cameraPoseInBase(u.robot.pan_tilt, pt.x(), pt.y());
    f.pose_known = true;
    const ArmState as = arm.state();
    if (i == 0) kalman.reset(as.estimated_pose * u.centre_G, f.stamp_s);
    const auto t0 = Clock::now();
    const auto c = frameToCloud(f);
    const double cloud_ms = msSince(t0);
    const auto t1 = Clock::now();
    const FrameDetections d = detector.detect(f);
    const double detect_ms = msSince(t1);
    const auto t2 = Clock::now();
    const GripperObservation g =
        finger_detector.detect(c, f.intrinsics, f.T_base_camera.inverse() * as.estimated_pose, as.gripper_width_m);
    kalman.predict(f.stamp_s);
    if (g.gripper_in_camera)
      kalman.update(f.T_base_camera * *g.gripper_in_camera);
    else
      kalman.failure();
    const double gripper_ms = msSince(t2);
    if (!timed) continue;
    fig.cloud.ms.push_back(cloud_ms);
    fig.detect.ms.push_back(detect_ms);
    fig.gripper.ms.push_back(gripper_ms);
    fig.total.ms.push_back(cloud_ms + detect_ms + gripper_ms);
    fig.rois_per_frame.push_back(d.rois);
    fig.frames_with_detection += !d.detections.empty();
    fig.frames_with_gripper += bool(g.gripper_in_camera);
  }
}

void printPerceptionJson(const BenchPerceptionOptions& o, const PerceptionFigures& fig) {
  const double median = nearestRankQuantile(fig.total.ms, 0.5);
  nlohmann::json j;
  j["object"] = o.object;
  j["frames"] = int(fig.total.ms.size());
  j["placements"] = o.placements;
  j["threads"] = 1;
  j["warmup_frames_per_placement"] = o.warmup;
  for (const Stage* st : {&fig.cloud, &fig.detect, &fig.gripper, &fig.total})
    j["stages"][st->name] = {{"median_ms", nearestRankQuantile(st->ms, 0.5)},
                             {"p90_ms", nearestRankQuantile(st->ms, 0.9)},
                             {"max_ms", nearestRankQuantile(st->ms, 1.0)}};
  j["median_ms"] = median;
  j["target_ms"] = o.target_ms;
  j["median_over_target"] = median / o.target_ms;
  j["frame_period_ms"] = 1000.0 / 30;
  j["rois_median"] = nearestRankQuantile(fig.rois_per_frame, 0.5);
  j["frames_with_object_detection"] = fig.frames_with_detection;
  j["frames_with_gripper"] = fig.frames_with_gripper;
  j["meets_target"] = median <= o.target_ms;
  printJson(j);
}

void printText(const BenchPerceptionOptions& o, const PerceptionFigures& fig) {
  const int n = int(fig.total.ms.size());
  const double median = nearestRankQuantile(fig.total.ms, 0.5);
  std::printf(
      "perception per frame, one thread: %d frames (%d placements of %s, open gripper at the first approach stop)\n", n,
      o.placements, o.object.c_str());
  std::printf("  %-48s %8s %8s %8s\n", "stage", "median", "p90", "max");
  for (const Stage* st : {&fig.cloud, &fig.detect, &fig.gripper, &fig.total})
    std::printf("  %-48s %6.2f ms %6.2f ms %6.2f ms\n", st->name, nearestRankQuantile(st->ms, 0.5),
                nearestRankQuantile(st->ms, 0.9), nearestRankQuantile(st->ms, 1.0));
  std::printf(
      "  ROIs per frame (median): %.0f; frames with an object detection: %d/%d; with the gripper found: %d/%d\n",
      nearestRankQuantile(fig.rois_per_frame, 0.5), fig.frames_with_detection, n, fig.frames_with_gripper, n);
  std::printf("  median / target: %.2f ms / %.1f ms = %.2f (%s); 30 Hz frame period 33.3 ms\n", median, o.target_ms,
              median / o.target_ms, median <= o.target_ms ? "meets the target" : "MISSES the target");
}

void runBenchPerception(const BenchPerceptionOptions& o) {
  cv::setNumThreads(1);  // one thread, as the target says
  const std::string& cfg = o.config_dir;
  Setup u;
  u.objects = loadObjectCatalog(cfg + "/objects.yaml");
  u.object = u.objects.find(o.object);
  u.robot = loadRobotModel(cfg + "/robot.yaml");
  u.grasp = loadGraspConfig(cfg + "/grasp.yaml");
  u.dp = loadDetectorParams(cfg + "/perception.yaml");
  u.gp = loadGripperTrackerParams(cfg + "/perception.yaml");
  SimDatabaseOptions dbo;
  dbo.config_dir = cfg;
  dbo.quiet = o.json;
  u.db = simulatedReferenceDatabase(o.object, dbo);
  u.centre_G = graspCentreInGripper(u.robot.gripper);
  PerceptionFigures fig;
  for (int s = 1; s <= o.placements; ++s) benchPlacement(o, u, s, fig);
  if (o.json)
    printPerceptionJson(o, fig);
  else
    printText(o, fig);
}

}  // namespace

const CommandRegistration kBenchPerceptionCommand{
    {"bench perception",
     "Per-frame perception of the grasp loop (cloud, ROIs + SURF + database, gripper tracking), one thread",
     kConfigDir | kJson | kObject, "print the figures as JSON"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<BenchPerceptionOptions>();
      cmd->add_option("--placements", o->placements, "object placements (seeds 1..N)")
          ->check(CLI::Range(1, 1000))
          ->capture_default_str();
      cmd->add_option("--frames", o->frames, "timed frames per placement")
          ->check(CLI::Range(1, 10000))
          ->capture_default_str();
      cmd->add_option("--warmup", o->warmup, "untimed frames per placement first")
          ->check(CLI::Range(0, 1000))
          ->capture_default_str();
      cmd->add_option("--target-ms", o->target_ms, "median target")
          ->check(CLI::Range(0.1, 1000.0))
          ->capture_default_str();
      cmd->callback([o] { runBenchPerception(*o); });
      return o.get();
    }};

}  // namespace vsgrasp::cli
