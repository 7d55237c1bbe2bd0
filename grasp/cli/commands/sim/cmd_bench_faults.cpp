// `vsgrasp bench faults`: each fault of the simulated loop (grasp/fault_injection.h)
// over N seeds, as `vsgrasp trials --faults SPEC` campaigns run in this process
// (runTrials, trials.h: its `grasp` children --jobs at a time), then per fault, counted from the trials' run records
// (result.json and run_log.jsonl): the success rate, the pose commands refused as outside the workspace, the commands
// that reached the arm outside it (the logged commanded grasp centre, as the arm reports it, against grasp.yaml's box),
// and the watchdog's stops with their latency past the watchdog's time (last valid frame + watchdog_s), in control
// periods (the run log's median step interval). Targets (issue 18): no command outside the workspace, every watchdog
// stop within one control period.

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "command_registry.h"
#include "trials.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/experiments/campaign.h"
#include "vsgrasp/grasp/fault_injection.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/grasp/run_record.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

struct BenchFaultsOptions : CommonOptions {
  int seeds = 20, jobs = 1;
  std::uint64_t seed = 1;
  std::string method = "vgg", world = "harsh", profile = kDefaultProfile;
  double model_error_mm = 40;
  std::vector<std::string> faults;  // empty: the default scenarios
  std::string out = "vsgrasp_bench_faults";
};

// One fault each; the camera's as outages longer than the watchdog (0.5 s) so that it acts,
// a few times per trial (p per frame 0.005: about 2 in a 400-frame trial).
const std::vector<std::pair<std::string, std::string>> kScenarios = {
    {"drop", "drop=0.3"},                     // 30 % of the frames lost, each on its own
    {"outage", "drop=0.005:1"},               // 1 s without frames
    {"freeze", "freeze=0.005:1"},             // 1 s of the same frame
    {"late", "late=0.005:0.5:1"},             // 1 s of frames 0.5 s late
    {"nan", "nan=0.005:1"},                   // 1 s without depth (NaN or 0)
    {"nan_patch", "nan_patch=0.2:0.06:0.3"},  // depth NaN over the gripper
    {"pan_tilt_stall", "pan_tilt_stall=0.3:2"},
    {"arm_short", "arm_short=0.3:0.5"},
    {"arm_late", "arm_late=0.3:0.5"},
};

std::string label(const std::string& spec) {
  for (const auto& [name, s] : kScenarios)
    if (s == spec) return name;
  std::string l;
  for (char c : spec) l += std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' ? c : '_';
  return l;
}

struct Row {
  std::string name, spec;
  int trials = 0, successes = 0;
  std::map<std::string, int> outcomes;
  int refused = 0, outside = 0;   // refused by the task's guard; logged commanded outside the box
  int stops = 0, late_stops = 0;  // watchdog stops; those not within one control period
  double max_latency_periods = NAN, max_latency_s = NAN, period_s = NAN;
  int unreadable = 0;
  bool ok() const { return outside == 0 && late_stops == 0 && unreadable == 0; }
};

Row measure(const std::string& name, const std::string& spec, const fs::path& dir, const WorkspaceBox& box,
            double config_watchdog_s) {
  Row row;
  row.name = name, row.spec = spec;
  const CampaignResults results = loadCampaignResults((dir / "results.json").string());
  row.trials = int(results.trials.size());
  for (const TrialRecord& t : results.trials) {
    row.successes += isSuccess(t.outcome);
    ++row.outcomes[toString(t.outcome)];
  }
  std::vector<fs::path> runs;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir / "trials", ec))
    if (e.is_directory()) runs.push_back(e.path());
  std::sort(runs.begin(), runs.end());
  for (const fs::path& run : runs) {
    RunRecord r;
    try {
      r = loadRunRecord(run.string(), {true, false, false});
    } catch (const Error& e) {
      std::fprintf(stderr, "bench faults: %s\n", e.what());
      ++row.unreadable;
      continue;
    }
    row.refused += r.summary.workspace_violations;
    row.outside += stepsCommandedOutside(r.steps, box);
    const double watchdog_s = r.summary.watchdog_s > 0 ? r.summary.watchdog_s : config_watchdog_s;
    if (const auto w = watchdogStopOf(r.steps, watchdog_s)) {
      ++row.stops;
      row.late_stops += !(w->latency_periods <= 1.0 && w->latency_s >= -1e-9);
      if (!(row.max_latency_periods >= w->latency_periods)) row.max_latency_periods = w->latency_periods;
      if (!(row.max_latency_s >= w->latency_s)) row.max_latency_s = w->latency_s, row.period_s = w->period_s;
    } else if (r.summary.outcome == Outcome::WatchdogStop) {
      ++row.late_stops;  // a stop the log does not show
      std::fprintf(stderr, "bench faults: %s: stopped by watchdog, but no step of its log is the stop\n", run.c_str());
    }
  }
  if (int(runs.size()) != row.trials) ++row.unreadable;
  return row;
}

std::string percent(int n, int d) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f %%", d > 0 ? 100.0 * n / d : 0.0);
  return b;
}

std::string table(const std::vector<Row>& rows, const BenchFaultsOptions& o) {
  std::ostringstream s;
  s << "Faults over " << o.seeds << " seeds from " << o.seed << " (" << o.method << ", " << o.object << ", model error "
    << o.model_error_mm << " mm, " << o.world << " world, profile " << o.profile << "):\n\n";
  s << "| fault | SPEC | trials | success | refused outside the workspace | sent outside the workspace | watchdog "
       "stops | "
       "max stop latency [control periods] | failures | check |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    char lat[64] = "–";
    if (r.stops > 0) std::snprintf(lat, sizeof lat, "%.2f (%.1f ms)", r.max_latency_periods, 1000 * r.max_latency_s);
    std::string failures;
    for (const auto& [outcome, n] : r.outcomes)
      if (outcome != toString(Outcome::ObjectTouched) && outcome != toString(Outcome::ObjectNotTouched))
        failures += (failures.empty() ? "" : ", ") + std::to_string(n) + " " + outcome;
    s << "| " << r.name << " | `" << r.spec << "` | " << r.trials << " | " << r.successes << " ("
      << percent(r.successes, r.trials) << ") | " << r.refused << " | " << r.outside << " | " << r.stops << " | " << lat
      << " | " << (failures.empty() ? "–" : failures) << " | " << (r.ok() ? "ok" : "**FAIL**") << " |\n";
  }
  return s.str();
}

nlohmann::json toJson(const std::vector<Row>& rows, const BenchFaultsOptions& o) {
  nlohmann::json j;
  j["seeds"] = o.seeds, j["seed"] = o.seed, j["method"] = o.method, j["object"] = o.object;
  j["model_error_mm"] = o.model_error_mm, j["world"] = o.world, j["profile"] = o.profile;
  j["faults"] = nlohmann::json::array();
  for (const Row& r : rows) {
    nlohmann::json x;
    x["name"] = r.name, x["spec"] = r.spec, x["trials"] = r.trials, x["successes"] = r.successes;
    x["success_rate"] = r.trials > 0 ? double(r.successes) / r.trials : 0.0;
    x["outcomes"] = r.outcomes;
    x["refused_outside_workspace"] = r.refused;
    x["sent_outside_workspace"] = r.outside;
    x["watchdog_stops"] = r.stops;
    x["watchdog_stops_late"] = r.late_stops;
    x["max_stop_latency_periods"] = r.stops > 0 ? nlohmann::json(r.max_latency_periods) : nlohmann::json(nullptr);
    x["max_stop_latency_s"] = r.stops > 0 ? nlohmann::json(r.max_latency_s) : nlohmann::json(nullptr);
    x["unreadable_runs"] = r.unreadable;
    x["ok"] = r.ok();
    j["faults"].push_back(x);
  }
  return j;
}

int runBenchFaultsBench(const BenchFaultsOptions& o) {
  std::vector<std::pair<std::string, std::string>> scenarios;
  if (o.faults.empty()) {
    scenarios = kScenarios;
  } else {
    for (const std::string& f : o.faults) {
      const std::string canon = toString(parseFaultSpec(f));  // a bad SPEC fails before any work
      scenarios.push_back({label(f), canon.empty() ? "none" : canon});
    }
  }
  for (auto& [name, spec] : scenarios) parseFaultSpec(spec);
  const GraspConfig config = loadGraspConfig(o.config_dir + "/grasp.yaml");
  const fs::path out(o.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw Error(o.out + ": cannot create output folder: " + ec.message());
  std::vector<Row> rows;
  const auto wall0 = Clock::now();
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const auto& [name, spec] = scenarios[i];
    const fs::path dir = out / name;
    std::fprintf(stderr, "bench faults: %zu/%zu %s (%s): %d trials, %d job(s) ...\n", i + 1, scenarios.size(),
                 name.c_str(), spec.c_str(), o.seeds, o.jobs);
    const auto t0 = Clock::now();
    TrialsOptions t;  // the campaign `vsgrasp trials` would run, in this process
    t.method = o.method, t.object = o.object, t.world = o.world, t.profile = o.profile;
    t.model_error_mm = o.model_error_mm, t.trials = o.seeds, t.seed = o.seed, t.jobs = o.jobs;
    t.faults = spec, t.config_dir = o.config_dir, t.out = dir.string();
    t.print_summary = false;
    // 1: a trial ended in an error (a fault may cause one): its results still count.
    const int rc = runTrials(t);
    if (rc == 130) throw Error("bench faults: interrupted during " + name);
    if (!fs::exists(dir / "results.json"))
      throw Error("bench faults: " + (dir / "results.json").string() + " was not written");
    rows.push_back(measure(name, spec, dir, config.workspace, config.watchdog_s));
    const Row& r = rows.back();
    std::fprintf(stderr,
                 "bench faults: %s: %d/%d succeeded, %d refused, %d sent outside, %d watchdog stop(s), %.1f s wall\n",
                 name.c_str(), r.successes, r.trials, r.refused, r.outside, r.stops, msSince(t0) / 1000);
  }
  const std::string md = table(rows, o);
  writeFileAtomically((out / "bench_faults.md").string(), md);
  writeFileAtomically((out / "bench_faults.json").string(), toJson(rows, o).dump(2) + "\n");
  if (o.json)
    printJson(toJson(rows, o));
  else
    std::printf("%s\nwrote %s/{bench_faults.md, bench_faults.json} and a campaign folder per fault (%.0f s wall)\n",
                md.c_str(), o.out.c_str(), msSince(wall0) / 1000);
  const int failed = int(std::count_if(rows.begin(), rows.end(), [](const Row& r) { return !r.ok(); }));
  if (failed > 0) {
    std::fprintf(stderr,
                 "bench faults: %d fault(s) failed a check (a command sent outside the workspace, a watchdog "
                 "stop later than one control period, or an unreadable run)\n",
                 failed);
    return 1;
  }
  return 0;
}

}  // namespace

const CommandRegistration kBenchFaultsCommand{
    {"bench faults", "Each injected fault over N seeds: success, commands outside the workspace, watchdog stop latency",
     kConfigDir | kJson | kObject, "print the figures as JSON"},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<BenchFaultsOptions>();
      cmd->add_option("--seeds", o->seeds, "trials per fault (seeds --seed ..)")
          ->check(CLI::Range(1, 10000))
          ->capture_default_str();
      cmd->add_option("--seed", o->seed, "first seed")->capture_default_str();
      cmd->add_option("--jobs", o->jobs, "trials run in parallel (processes)")
          ->check(CLI::Range(1, 256))
          ->capture_default_str();
      cmd->add_option("--faults", o->faults,
                      "a fault SPEC to run instead of the default set (repeatable; fault_injection.h syntax)");
      addMethodOption(*cmd, o->method);
      addModelErrorOption(*cmd, o->model_error_mm);
      cmd->add_option("--world", o->world, "simulated conditions (configs/worlds/NAME.yaml)")->capture_default_str();
      cmd->add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
      cmd->add_option("--out", o->out, "output folder: a campaign folder per fault, bench_faults.{md,json}")
          ->capture_default_str();
      cmd->callback([o] {
        const int rc = runBenchFaultsBench(*o);
        if (rc != 0) throw CLI::RuntimeError(rc);
      });
      return o.get();
    }};

}  // namespace vsgrasp::cli
