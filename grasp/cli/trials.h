#pragma once
// `vsgrasp trials` as a function: `bench faults` runs its campaigns through it.
#include <cstdint>
#include <optional>
#include <string>

#include "command_registry.h"
#include "vsgrasp/grasp/method_profile.h"

namespace vsgrasp::cli {

struct TrialsOptions : CommonOptions {  // config_dir must be set; object: a name, all, or empty (the default)
  std::string method = "both", world = "harsh", out = "vsgrasp_trials", shard = "1/1";
  std::string profile = kDefaultProfile;
  double model_error_mm = 0, trial_timeout_s = 900;
  int trials = 50, jobs = 1, distractors = 0;
  std::uint64_t seed = 1;
  std::optional<std::string> faults;  // unset: grasp.yaml's
  bool print_summary = true;  // the table (or JSON) on stdout; results.json and report.md are written either way
};

// Runs the campaign into o.out (results.json, report.md, plots, trials/): 0, 1 when a
// trial ended in an error, 130 when interrupted. Throws vsgrasp::Error on bad options.
int runTrials(const TrialsOptions& o);

}  // namespace vsgrasp::cli
