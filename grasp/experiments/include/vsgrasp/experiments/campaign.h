#pragma once
// Grasp campaigns: the paper's experiments (Tables I and II, Fig. "Histogram
// of convergence time") as N trials per method on fresh placements. This
// header is the bookkeeping only — which trials a campaign (or one shard of
// it) runs, their results as JSON, merging shards, the tables and plots —
// so that it is testable without running a trial; `vsgrasp trials` runs them.
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vsgrasp/grasp/grasp_task.h"

namespace vsgrasp {

struct CampaignSpec {
  // The objects grasped, each in its own trials (the paper: one object). Every trial's
  // database holds all five objects' references, whichever is grasped.
  std::vector<std::string> objects;  // names in objects.yaml (the CLI's default: defaultObjectName)
  std::string world = "harsh";       // the simulated conditions (configs/worlds/NAME.yaml)
  int distractors = 0;               // other objects of the set on the table in every trial
  std::vector<GraspMethod> methods{GraspMethod::NVGG, GraspMethod::VGG};
  double model_error_mm = 0;
  int trials = 50;                  // per method and object (the paper: 50)
  std::uint64_t seed = 1;           // trial k uses seed + k, for every method: same placements
  std::string profile = "vsgrasp";  // the method profile's name (configs/profiles/)
  std::string faults;               // fault injection SPEC, canonical (fault_injection.h); "" none
};

// --distractors N: 0 to the number of other objects in the catalogue; throws
// vsgrasp::Error naming the flag and the limit otherwise.
void checkDistractors(int n, const ObjectCatalog& catalog);

struct TrialSpec {
  int index = 0;  // 0 .. trials-1
  std::uint64_t seed = 1;
  GraspMethod method = GraspMethod::VGG;
  std::string object;
};

// The trials of shard `shard` (0-based) of `shard_count`: trial indices k with
// k mod shard_count == shard (interleaved, so slices take equal time), every
// object and method of each. Throws when the shard is out of range.
std::vector<TrialSpec> planTrials(const CampaignSpec& c, int shard = 0, int shard_count = 1);

struct TrialRecord {
  TrialSpec spec;
  Outcome outcome = Outcome::Error;
  double time_s = -1;               // simulated, start to end of the task
  double detect_time_s = -1;        // convergence of the object position filter (-1: never)
  double final_error_mm = -1;       // |target - visual estimate| when closing (-1: did not close)
  double true_final_error_mm = -1;  // true horizontal grasp-centre offset from the axis at closing
  int corrections = 0, waits = 0;
  double wall_s = 0;
  std::string error;             // faults: what failed (Outcome::Error, WatchdogStop)
  int workspace_violations = 0;  // pose commands the task refused as outside its workspace
  // Compute measured (sim_clock.h): the controller's time per control step, median (ms); -1: free.
  double compute_ms_median = -1;
};

struct CampaignResults {
  CampaignSpec spec;
  std::string shard = "1/1";  // which slice, or "merged"
  std::vector<TrialRecord> trials;
  double wall_s = 0;
  std::string machine, date, version;  // where and when it was measured
};

// The most a results file may plan: trials_per_method as `vsgrasp trials --trials`
// allows, and trials_per_method x methods x objects.
inline constexpr int kMaxTrialsPerMethod = 100000;
inline constexpr std::uint64_t kMaxCampaignTrials = 1000000;

nlohmann::json toJson(const CampaignResults& r);
// Throws vsgrasp::Error naming `source` and the offending field: missing or of
// the wrong type, integers out of range (trials_per_method 1..kMaxTrialsPerMethod,
// index 0..trials_per_method-1, seeds >= 0), a method or object named twice, a plan
// over kMaxCampaignTrials, a trial that appears twice.
CampaignResults campaignFromJson(const nlohmann::json& j, const std::string& source);
CampaignResults loadCampaignResults(const std::string& path);                 // throws naming the file
void saveCampaignResults(const std::string& path, const CampaignResults& r);  // atomically

// Combines shards of one campaign. Throws when their specs differ or a trial
// appears twice; trials come out in (object, method, index) order. Missing trials are
// allowed (a partial campaign) and listed by missingTrials().
CampaignResults mergeCampaignResults(const std::vector<CampaignResults>& parts);
std::vector<TrialSpec> missingTrials(const CampaignResults& r);
std::size_t missingTrialCount(const CampaignResults& r);  // missingTrials().size(), without listing them

struct MethodSummary {
  int trials = 0;
  std::array<int, kOutcomes> counts{};  // by Outcome
  int successes = 0;
  double success_rate = 0, not_touched_rate = 0;
  double detected_within_2s_rate = 0;  // of all trials (the paper's "more than 60 % within 2 s")
  double detected_over_4s_rate = 0;    // of all trials
  double median_detect_time_s = -1, median_true_final_error_mm = -1;
};
// Of method `m`'s trials; of one object's only when `object` is not empty.
MethodSummary summarize(const CampaignResults& r, GraspMethod m, const std::string& object = "");
nlohmann::json summaryJson(const CampaignResults& r);  // {"methods": {...}, "model_error_mm", "wall_s"}

// The paper's table layout (Result / Count / Frequency, Success and Failure
// with their sub-rows, zero rows left out) for every method, in Markdown; with
// several objects, then a row per object and method.
std::string markdownReport(const CampaignResults& r);

// PNG plots: `convergence_time.png` (histogram of the object-detection
// convergence time per method, 1 s bins) and `outcomes.png` (outcome
// frequencies per method). Throws naming the file on a write failure.
void writeCampaignPlots(const CampaignResults& r, const std::string& dir);

}  // namespace vsgrasp
