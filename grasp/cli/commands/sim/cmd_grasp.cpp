// `vsgrasp grasp`: the main job — one grasp trial on the simulated work cell
// (paper sections VI-VII), with progress, a run log and key debug images.
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

#include "command_registry.h"
#include "sim_options.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/crash_handler.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/experiments/campaign.h"
#include "vsgrasp/experiments/sim_trial.h"
#include "vsgrasp/grasp/fault_injection.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/grasp/run_record.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

struct GraspOptions : CommonOptions {
  std::string world = "harsh", method = "vgg", out = "vsgrasp_grasp";
  std::string profile = kDefaultProfile;
  double model_error_mm = 0;
  std::uint64_t seed = 1;
  int distractors = 0;
  std::optional<std::string> faults;  // unset: grasp.yaml's
  bool quiet = false, no_clouds = false;
};

// The named counts of what the fault wrappers did (result.json faults_injected).
std::map<std::string, int> countsByName(const FaultCounts& c) {
  return {{"frames", c.frames},
          {"dropped", c.dropped},
          {"frozen", c.frozen},
          {"late", c.late},
          {"no_depth", c.no_depth},
          {"patched", c.patched},
          {"mount_commands", c.mount_commands},
          {"mount_stalls", c.mount_stalls},
          {"mount_commands_held", c.mount_commands_held},
          {"arm_commands", c.arm_commands},
          {"arm_short", c.arm_short},
          {"arm_late", c.arm_late},
          {"arm_late_refused", c.arm_late_refused}};
}

// One line per phase change and at most one a second.
class ProgressPrinter {
 public:
  void operator()(const StepRecord& s) {
    if (s.phase == shown_ && s.time_s - last_print_ < 1.0) return;
    shown_ = s.phase, last_print_ = s.time_s;
    std::printf("[%6.2f s] %-8s", s.time_s, toString(s.phase));
    if (s.object)
      std::printf(" object (%.3f, %.3f, %.3f) Q %.4f%s", s.object->x(), s.object->y(), s.object->z(), s.object_q,
                  s.object_reliable ? " reliable" : "");
    if (s.gripper && s.target)
      std::printf(" | gripper %.0f mm from target, std %.1f mm, %d finger(s)%s", 1000 * (*s.target - *s.gripper).norm(),
                  1000 * std::sqrt(s.gripper_cov.trace() / 3), s.fingers_seen, s.waiting ? ", waiting" : "");
    std::printf("\n");
    std::fflush(stdout);
  }

 private:
  Phase shown_ = Phase::Done;
  double last_print_ = -1;
};

RunSummary summaryOf(const SimTrialResult& r) {
  RunSummary s;
  s.outcome = r.result.outcome;
  s.error = r.result.error;
  s.time_s = r.result.time_s;
  s.detect_time_s = r.result.detect_time_s;
  s.final_error_mm = r.result.final_error_m >= 0 ? 1000 * r.result.final_error_m : -1.0;
  s.true_final_error_mm = r.true_final_error_m >= 0 ? 1000 * r.true_final_error_m : -1.0;
  s.object_truth_m = r.object_truth;
  s.model_error_vector_m = r.model_error_m;
  s.corrections = r.result.corrections;
  s.waits = r.result.waits;
  s.unreachable_corrections = r.result.unreachable;
  s.first_touch = r.first_touch;
  s.wall_s = r.wall_s;
  s.perception_ms_median = r.perception_ms_median;
  s.compute = r.compute;
  if (r.compute == "measured") s.compute_ms_median = r.compute_ms_median, s.compute_ms_max = r.compute_ms_max;
  s.workspace_violations = r.result.workspace_violations;
  s.invalid_frames = r.result.invalid_frames;
  s.last_valid_frame_s = r.result.last_valid_frame_s;
  s.watchdog_stop_s = r.result.watchdog_stop_s;
  if (!r.faults.empty()) s.faults_injected = countsByName(r.faults_injected);
  return s;
}

void printResult(const GraspOptions& o, const SimTrialResult& r, const RunRecord& record) {
  const RunSummary& s = record.summary;
  if (o.json) {
    nlohmann::json j;
    j["outcome"] = toString(s.outcome);
    j["success"] = isSuccess(s.outcome);
    j["time_s"] = s.time_s;
    j["detect_time_s"] = s.detect_time_s;
    j["final_error_mm"] = s.final_error_mm;
    j["workspace_violations"] = s.workspace_violations;
    if (!s.error.empty()) j["error"] = s.error;
    printJson(j);
    return;
  }
  std::printf(
      "outcome: %s (%s) after %.2f s simulated, %.1f s wall; object reliable after %.2f s; "
      "final gripper error %.1f mm (visual), %.1f mm (true, horizontal); %d corrections, %d waits\n",
      toString(s.outcome), isSuccess(s.outcome) ? "success" : "failure", s.time_s, s.wall_s, s.detect_time_s,
      1000 * r.result.final_error_m, 1000 * r.true_final_error_m, s.corrections, s.waits);
  if (!s.error.empty()) std::printf("error: %s\n", s.error.c_str());
  if (r.compute == "measured")
    std::printf(
        "time: camera latency %.0f ms, compute measured x%.2f (%s): %.1f ms per control step (median), %.1f ms "
        "at most; %d frames exposed\n",
        1000 * r.camera_latency_s, r.compute_scale, r.compute_source.c_str(), r.compute_ms_median, r.compute_ms_max,
        r.frames_exposed);
  else if (!r.compute.empty())
    std::printf("time: camera latency %.0f ms, compute free (%s): the physics waits for the controller\n",
                1000 * r.camera_latency_s, r.compute_source.c_str());
  if (!record.metadata.faults.empty() || s.workspace_violations > 0) {
    std::printf(
        "faults %s: %d of %zu control steps without a usable frame; %d pose command(s) refused as outside "
        "the workspace\n",
        record.metadata.faults.empty() ? "none" : record.metadata.faults.c_str(), s.invalid_frames, record.steps.size(),
        s.workspace_violations);
  }
  std::printf("wrote %s/{run.json, result.json, run_log.jsonl, run.mcap}, %zu debug images and %zu key frames\n",
              o.out.c_str(), record.images.size(), record.snapshots.size());
}

int runGrasp(const GraspOptions& o) {
  SimTrialOptions t;
  t.object = o.object;
  t.method = parseGraspMethod(o.method);
  t.model_error_m = o.model_error_mm / 1000;
  t.seed = o.seed;
  t.config_dir = o.config_dir;
  t.world = o.world;
  t.distractors = o.distractors;
  t.profile = o.profile;
  worldFile(o.config_dir, o.world);  // an unknown world fails before any work
  const std::string profile = loadMethodProfile(o.profile, o.config_dir).name;  // so do unknown profiles
  const ObjectCatalog catalog = loadObjectCatalog(o.config_dir + "/objects.yaml");
  catalog.find(o.object);  // ... and unknown objects
  checkDistractors(o.distractors, catalog);
  const GraspConfig config = loadGraspConfig(o.config_dir + "/grasp.yaml");
  const std::string faults = toString(parseFaultSpec(o.faults ? *o.faults : config.faults));  // ... and bad faults
  t.faults = faults;
  checkRunFolderWritable(o.out);  // ... and so does an output folder the record cannot go to
  // A crash of this trial leaves its backtrace in the run folder; an earlier run's report is not this one's.
  const fs::path crash_report = fs::absolute(o.out) / "crash.txt";
  std::error_code ec;
  fs::remove(crash_report, ec);
  setCrashReportFile(crash_report.string());
  RunMetadata meta;
  meta.object = o.object;
  meta.method = t.method;
  meta.seed = o.seed;
  meta.model_error_mm = o.model_error_mm;
  meta.world = o.world;
  meta.profile = profile;
  meta.faults = faults;
  meta.config_dir = fs::absolute(o.config_dir).string();
  RunRecordWriter record(meta);  // saved at the end, into place at once: no half-written run folder
  ProgressPrinter progress;
  const bool show = !o.json && !o.quiet;
  auto on_step = [&](const StepRecord& s) {
    record.addStep(s);
    if (show) progress(s);
  };
  auto on_image = [&](const std::string& name, const cv::Mat& img) { record.addImage(name, img); };
  auto on_snapshot = [&](const Snapshot& s) {
    if (!o.no_clouds) record.addSnapshot(s);
  };
  if (show)
    std::printf("grasp: %s, %s, profile %s, %s world, model error %.0f mm, seed %llu%s%s\n", o.object.c_str(),
                toString(t.method), profile.c_str(), o.world.c_str(), o.model_error_mm, (unsigned long long)o.seed,
                faults.empty() ? "" : ", faults ", faults.c_str());
  const SimTrialResult r = runSimTrial(t, on_step, on_image, on_snapshot);
  RunMetadata with = meta;
  for (const auto& [name, at] : r.distractors) with.distractors.push_back(name);
  record.setMetadata(with);
  RunSummary summary = summaryOf(r);
  summary.watchdog_s = config.watchdog_s;
  record.setSummary(summary);
  record.save(o.out);
  printResult(o, r, record.record());
  if (r.result.outcome == Outcome::Error) {
    std::fprintf(stderr, "vsgrasp grasp: %s\n", r.result.error.c_str());
    return 1;
  }
  return isSuccess(r.result.outcome) ? 0 : 4;
}

}  // namespace

const CommandRegistration kGraspCommand{
    {"grasp", "One grasp trial on the simulated work cell (the main job)", kConfigDir | kJson | kObject,
     "print one JSON object: outcome, success, time_s, detect_time_s, final_error_mm"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<GraspOptions>();
      cmd->add_option("--world", o->world, kWorldHelp)->capture_default_str();
      cmd->add_option("--distractors", o->distractors,
                      "other objects of the set on the table (beyond the paper; sim.yaml distractors)")
          ->capture_default_str();
      addMethodOption(*cmd, o->method);
      addModelErrorOption(*cmd, o->model_error_mm);
      cmd->add_option("--seed", o->seed, "trial seed: placement, arm error, model error")->capture_default_str();
      cmd->add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
      cmd->add_option("--faults", o->faults, kFaultsHelp);
      cmd->add_option("--out", o->out,
                      "output folder: the run record (run.json, result.json, run_log.jsonl, debug images, key frames)")
          ->capture_default_str();
      cmd->add_flag("--quiet", o->quiet, "no progress lines");
      cmd->add_flag("--no-clouds", o->no_clouds, "do not write the key frames (their PCD files)");
      cmd->callback([o] {
        const int rc = runGrasp(*o);
        if (rc != 0) throw CLI::RuntimeError(rc);
      });
      return o.get();
    }};

}  // namespace vsgrasp::cli
