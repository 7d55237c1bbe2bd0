// `vsgrasp grasp`: the main job — one grasp trial on the simulated work cell
// (paper sections VI-VII), with progress, a run log and key debug images.
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/sim/sim_trial.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

struct GraspOptions {
  std::string object = "water_bottle", method = "vgg", out = "vsgrasp_grasp", config_dir = defaultConfigDir();
  double model_error_mm = 0;
  std::uint64_t seed = 1;
  bool json = false, quiet = false, no_clouds = false;
};

nlohmann::json pose(const Eigen::Isometry3d& T) {  // 4x4, row-major
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) j.push_back(T.matrix()(r, c));
  return j;
}

int runGrasp(const GraspOptions& o) {
  SimTrialOptions t;
  t.object = o.object;
  t.method = parseGraspMethod(o.method);
  t.model_error_m = o.model_error_mm / 1000;
  t.seed = o.seed;
  t.config_dir = o.config_dir;
  loadObjectCatalog(o.config_dir + "/objects.yaml").find(o.object);  // unknown names fail before any work
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw Error(o.out + ": cannot create output folder: " + ec.message());
  std::ostringstream log;  // written at the end, atomically: no half-written run log
  std::vector<std::pair<std::string, cv::Mat>> images;
  Phase shown = Phase::Done;
  double last_print = -1;
  const bool progress = !o.json && !o.quiet;
  auto on_step = [&](const StepRecord& s) {
    nlohmann::json j;
    j["t"] = s.time_s;
    j["phase"] = toString(s.phase);
    if (s.object) j["object"] = vec(*s.object), j["object_q"] = s.object_q, j["object_reliable"] = s.object_reliable;
    j["detections"] = s.detections;
    if (s.gripper) {
      j["gripper"] = vec(*s.gripper);
      j["gripper_std_m"] = {std::sqrt(s.gripper_cov(0, 0)), std::sqrt(s.gripper_cov(1, 1)), std::sqrt(s.gripper_cov(2, 2))};
    }
    j["fingers_seen"] = s.fingers_seen;
    if (!s.gripper_failure.empty()) j["gripper_failure"] = s.gripper_failure;
    j["commanded"] = vec(s.commanded);
    if (s.target) j["target"] = vec(*s.target);
    j["waiting"] = s.waiting;
    j["perception_ms"] = s.perception_ms;
    log << j.dump() << "\n";
    if (!progress) return;
    if (s.phase != shown || s.time_s - last_print >= 1.0) {
      shown = s.phase, last_print = s.time_s;
      std::printf("[%6.2f s] %-8s", s.time_s, toString(s.phase));
      if (s.object) std::printf(" object (%.3f, %.3f, %.3f) Q %.4f%s", s.object->x(), s.object->y(), s.object->z(),
                                s.object_q, s.object_reliable ? " reliable" : "");
      if (s.gripper && s.target)
        std::printf(" | gripper %.0f mm from target, std %.1f mm, %d finger(s)%s",
                    1000 * (*s.target - *s.gripper).norm(), 1000 * std::sqrt(s.gripper_cov.trace() / 3), s.fingers_seen,
                    s.waiting ? ", waiting" : "");
      std::printf("\n");
      std::fflush(stdout);
    }
  };
  auto on_image = [&](const std::string& name, const cv::Mat& img) { images.emplace_back(name, img.clone()); };
  std::vector<Snapshot> snapshots;
  auto on_snapshot = [&](const Snapshot& s) {
    if (o.no_clouds) return;
    Snapshot copy = s;
    copy.frame.color = s.frame.color.clone(), copy.frame.depth = s.frame.depth.clone();
    snapshots.push_back(std::move(copy));
  };
  if (progress)
    std::printf("grasp: %s, %s, model error %.0f mm, seed %llu\n", o.object.c_str(), toString(t.method),
                o.model_error_mm, (unsigned long long)o.seed);
  const SimTrialResult r = runSimTrial(t, on_step, on_image, on_snapshot);
  nlohmann::json summary;
  summary["outcome"] = toString(r.result.outcome);
  summary["success"] = isSuccess(r.result.outcome);
  summary["time_s"] = r.result.time_s;
  summary["detect_time_s"] = r.result.detect_time_s;
  summary["final_error_mm"] = r.result.final_error_m >= 0 ? 1000 * r.result.final_error_m : -1.0;
  summary["true_final_error_mm"] = r.true_final_error_m >= 0 ? 1000 * r.true_final_error_m : -1.0;
  summary["object_truth_m"] = vec(r.object_truth);
  summary["corrections"] = r.result.corrections;
  if (!r.first_touch.empty()) summary["first_touch"] = r.first_touch;
  summary["waits"] = r.result.waits;
  summary["unreachable_corrections"] = r.result.unreachable;
  summary["object"] = o.object;
  summary["method"] = toString(t.method);
  summary["model_error_mm"] = o.model_error_mm;
  summary["model_error_vector_m"] = vec(r.model_error_m);
  summary["seed"] = o.seed;
  summary["wall_s"] = r.wall_s;
  summary["perception_ms_median"] = r.perception_ms_median;
  if (!r.result.error.empty()) summary["error"] = r.result.error;
  writeFileAtomically((fs::path(o.out) / "run_log.jsonl").string(), log.str());
  writeFileAtomically((fs::path(o.out) / "result.json").string(), summary.dump(2) + "\n");
  for (const auto& [name, img] : images) writeImage((fs::path(o.out) / (name + ".png")).string(), img);
  // Key frames as organised clouds (camera frame) with their poses: what vsgrasp-viewer shows of a run.
  nlohmann::json snaps = nlohmann::json::array();
  for (const Snapshot& s : snapshots) {
    const std::string pcd = s.name + ".pcd";
    writePcd((fs::path(o.out) / pcd).string(), *frameToCloud(s.frame));
    nlohmann::json j;
    j["name"] = s.name;
    j["pcd"] = pcd;
    j["time_s"] = s.time_s;
    j["T_base_camera"] = pose(s.frame.T_base_camera);
    const PinholeIntrinsics& k = s.frame.intrinsics;
    j["intrinsics"] = {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}, {"width", k.width}, {"height", k.height}};
    if (s.T_base_gripper) j["T_base_gripper"] = pose(*s.T_base_gripper), j["opening_m"] = s.opening_m;
    snaps.push_back(j);
  }
  nlohmann::json run;
  run["object"] = o.object;
  run["method"] = toString(t.method);
  run["config_dir"] = fs::absolute(o.config_dir).string();
  run["snapshots"] = snaps;
  if (!o.no_clouds) writeFileAtomically((fs::path(o.out) / "snapshots.json").string(), run.dump(2) + "\n");
  if (o.json) {
    nlohmann::json j;
    for (const char* k : {"outcome", "success", "time_s", "detect_time_s", "final_error_mm"}) j[k] = summary[k];
    if (!r.result.error.empty()) j["error"] = r.result.error;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("outcome: %s (%s) after %.2f s simulated, %.1f s wall; object reliable after %.2f s; "
                "final gripper error %.1f mm (visual), %.1f mm (true, horizontal); %d corrections, %d waits\n",
                toString(r.result.outcome), isSuccess(r.result.outcome) ? "success" : "failure", r.result.time_s,
                r.wall_s, r.result.detect_time_s, 1000 * r.result.final_error_m, 1000 * r.true_final_error_m,
                r.result.corrections, r.result.waits);
    if (!r.result.error.empty()) std::printf("error: %s\n", r.result.error.c_str());
    std::printf("wrote %s/{result.json, run_log.jsonl} and %zu debug images\n", o.out.c_str(), images.size());
  }
  if (r.result.outcome == Outcome::Error) {
    std::fprintf(stderr, "vsgrasp grasp: %s\n", r.result.error.c_str());
    return 1;
  }
  return isSuccess(r.result.outcome) ? 0 : 4;
}

}  // namespace

void addGraspCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("grasp", "One grasp trial on the simulated work cell (the main job)");
  auto o = std::make_shared<GraspOptions>();
  cmd->add_option("--object", o->object, "object to grasp (configs/objects.yaml)")->capture_default_str();
  cmd->add_option("--method", o->method, "vgg (visually guided) or nvgg (arm controller only)")
      ->check(CLI::IsMember({"vgg", "nvgg"}))
      ->capture_default_str();
  cmd->add_option("--model-error", o->model_error_mm, "mm, random vector added to the camera-arm transform of the model")
      ->check(CLI::Range(0.0, 500.0))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "trial seed: placement, arm error, model error")->capture_default_str();
  cmd->add_option("--out", o->out, "output folder (result.json, run_log.jsonl, debug images)")->capture_default_str();
  cmd->add_option("--config-dir", o->config_dir, "folder of the YAML configs")->capture_default_str();
  cmd->add_flag("--json", o->json, "print one JSON object: outcome, success, time_s, detect_time_s, final_error_mm");
  cmd->add_flag("--quiet", o->quiet, "no progress lines");
  cmd->add_flag("--no-clouds", o->no_clouds, "do not write the key frames (PCD + snapshots.json)");
  cmd->callback([o] {
    const int rc = runGrasp(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace vsgrasp::cli
