// `vsgrasp trials`: the paper's experiments — N grasp trials per method on
// fresh placements, run as `vsgrasp grasp` child processes (J at a time),
// then results.json, the paper's table (report.md) and plots.
// `vsgrasp trials merge DIR...` combines shards; `vsgrasp report DIR`
// regenerates the table and plots from results.json.
#include <sys/utsname.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include "command_registry.h"
#include "trials.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/crash_handler.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/experiments/campaign.h"
#include "vsgrasp/experiments/process_pool.h"
#include "vsgrasp/grasp/fault_injection.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/grasp/run_record.h"
#if VSGRASP_WITH_SIM
#include "vsgrasp/experiments/sim_trial.h"
#endif
#include "vsgrasp/version.h"

namespace fs = std::filesystem;

namespace vsgrasp::cli {

namespace {

std::pair<int, int> parseShard(const std::string& s) {
  int i = 0, n = 0;
  char extra = 0;
  if (std::sscanf(s.c_str(), "%d/%d%c", &i, &n, &extra) != 2 || n < 1 || i < 1 || i > n)
    throw Error("--shard '" + s + "': expected i/n with 1 <= i <= n (e.g. 2/4)");
  return {i - 1, n};
}

std::string machineDescription() {
  utsname u{};
  uname(&u);
  std::ostringstream s;
  s << u.nodename << " (" << u.sysname << " " << u.machine << ", " << std::thread::hardware_concurrency() << " cores)";
  return s.str();
}

std::string today() {
  const std::time_t t = std::time(nullptr);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%d", std::gmtime(&t));
  return b;
}

std::string clock(double s) {
  if (!(s >= 0)) return "--:--";
  const long v = long(s + 0.5);
  char b[32];
  if (v >= 3600)
    std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", v / 3600, v / 60 % 60, v % 60);
  else
    std::snprintf(b, sizeof b, "%ld:%02ld", v / 60, v % 60);
  return b;
}

std::string lastLine(const fs::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// Why a trial process that died of signal `sig` ended, pointing at its crash report;
// the report gets its symbolised frames here, outside the dead process.
std::string crashedTrialReason(int sig, const fs::path& dir) {
  std::string why = "trial process died of signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
  const fs::path crash = dir / "crash.txt";
  std::ifstream in(crash);
  if (!in) return why + ", no crash report: " + lastLine(dir / "output.txt");
  std::ostringstream text;
  text << in.rdbuf();
  in.close();
  try {
    writeFileAtomically(crash.string(), symbolizeCrashReport(text.str()));
  } catch (const std::exception&) {
    // the raw report stays as it is
  }
  return why + "; backtrace in " + crash.string();
}

std::string trialDirName(const TrialSpec& t) {
  char b[160];
  std::snprintf(b, sizeof b, "%s_%s_%03d_seed%llu", t.object.c_str(), toString(t.method), t.index,
                (unsigned long long)t.seed);
  return b;
}

// The run record a `vsgrasp grasp` child wrote (its summary), as a trial record.
TrialRecord readTrial(const TrialSpec& spec, const fs::path& dir, int exit_code, double wall_s,
                      const std::string& why) {
  TrialRecord t;
  t.spec = spec;
  t.wall_s = wall_s;
  if (!why.empty() || !fs::exists(dir / "run.json")) {
    t.outcome = Outcome::Error;
    t.error = !why.empty() ? why
                           : "trial process exited with " + std::to_string(exit_code) +
                                 " and wrote no run record: " + lastLine(dir / "output.txt");
    return t;
  }
  try {
    const RunSummary s = loadRunRecord(dir.string(), {false, false, false}).summary;
    t.outcome = s.outcome;
    t.time_s = s.time_s;
    t.detect_time_s = s.detect_time_s;
    t.final_error_mm = s.final_error_mm;
    t.true_final_error_mm = s.true_final_error_mm;
    t.corrections = s.corrections;
    t.waits = s.waits;
    t.error = s.error;
    t.workspace_violations = s.workspace_violations;
    t.compute_ms_median = s.compute == "measured" ? s.compute_ms_median : -1;
  } catch (const Error& e) {  // names the file: unreadable, foreign or other version
    t.outcome = Outcome::Error;
    t.error = std::string("unreadable trial record: ") + e.what();
  }
  return t;
}

// The `vsgrasp grasp` child process of trial `t`, writing into `dir`.
ChildProcess trialProcess(const std::string& exe, const TrialsOptions& o, const CampaignSpec& c, const TrialSpec& t,
                          const fs::path& dir) {
  ChildProcess p;
  p.argv = {exe,
            "grasp",
            "--quiet",
            "--no-clouds",
            "--object",
            t.object,
            "--distractors",
            std::to_string(o.distractors),
            "--world",
            o.world,
            "--method",
            toString(t.method),
            "--model-error",
            std::to_string(o.model_error_mm),
            "--seed",
            std::to_string(t.seed),
            "--profile",
            o.profile,
            "--faults",
            c.faults.empty() ? "none" : c.faults,
            "--out",
            dir.string(),
            "--config-dir",
            o.config_dir};
  p.log = (dir / "output.txt").string();
  p.timeout_s = o.trial_timeout_s;
  p.prepare = [dir] {
    fs::create_directories(dir);
    fs::remove(dir / "run.json");  // a stale record must not pass for this run's
    fs::remove(dir / "result.json");
  };
  return p;
}

class Progress {
 public:
  Progress(int total, bool tty) : total_(total), tty_(tty), start_(Clock::now()) {}
  void finished(const TrialRecord& t, int done) {
    const double elapsed = msSince(start_) / 1000;
    const double eta = done > 0 ? elapsed / done * (total_ - done) : -1;
    if (tty_) {
      const int width = 30, filled = total_ > 0 ? width * done / total_ : width;
      std::fprintf(stderr, "\r[%s%s] %d/%d trials  %s elapsed  ETA %s  last: %s seed %llu %s   ",
                   std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), done, total_,
                   clock(elapsed).c_str(), clock(eta).c_str(), toString(t.spec.method), (unsigned long long)t.spec.seed,
                   toString(t.outcome));
      if (done == total_) std::fprintf(stderr, "\n");
    } else {
      std::fprintf(stderr, "trial %d/%d: %s seed %llu: %s (%.1f s wall); elapsed %s, ETA %s\n", done, total_,
                   toString(t.spec.method), (unsigned long long)t.spec.seed, toString(t.outcome), t.wall_s,
                   clock(elapsed).c_str(), clock(eta).c_str());
    }
    std::fflush(stderr);
  }

 private:
  int total_;
  bool tty_;
  Clock::time_point start_;
};

void writeReport(const CampaignResults& r, const fs::path& dir) {
  writeFileAtomically((dir / "report.md").string(), markdownReport(r));
  writeCampaignPlots(r, dir.string());
}

void printOutcome(const CampaignResults& r, const fs::path& dir, bool json) {
  if (json) {
    printJson(summaryJson(r));
    return;
  }
  std::printf("%s\nwrote %s/{results.json, report.md, convergence_time.png, outcomes.png}\n", markdownReport(r).c_str(),
              dir.string().c_str());
}

// Runs the plan's trials as child processes, --jobs at a time (process_pool.h),
// into `done`; false when interrupted (the children are killed).
bool runPlan(const std::string& exe, const TrialsOptions& o, const CampaignSpec& c, const std::vector<TrialSpec>& plan,
             const fs::path& out, std::vector<TrialRecord>& done) {
  std::vector<ChildProcess> children;
  std::vector<fs::path> dirs;
  for (const TrialSpec& t : plan) {
    dirs.push_back(out / "trials" / trialDirName(t));
    children.push_back(trialProcess(exe, o, c, t, dirs.back()));
  }
  Progress progress(int(plan.size()), isatty(STDERR_FILENO) && !o.json);
  return runChildProcesses(children, o.jobs, [&](std::size_t i, const ChildExit& e) {
    std::string why;
    if (e.timed_out)
      why = "trial took longer than --trial-timeout " + std::to_string(int(o.trial_timeout_s)) + " s (wall); killed";
    else if (e.signal != 0)
      why = crashedTrialReason(e.signal, dirs[i]);
    done.push_back(readTrial(plan[i], dirs[i], e.exit_code, e.wall_s, why));
    progress.finished(done.back(), int(done.size()));
  });
}

// The campaign the options describe; unknown objects and bad distractor counts fail here.
CampaignSpec campaignSpecOf(const TrialsOptions& o, const ObjectCatalog& catalog) {
  CampaignSpec spec;
  if (o.object == "all") {
    spec.objects.clear();
    for (const ObjectSpec& s : catalog.objects) spec.objects.push_back(s.name);
  } else {
    spec.objects = {catalog.find(catalog.nameOr(o.object)).name};  // unknown names fail before any work
  }
  spec.world = o.world;
  spec.distractors = o.distractors;
  checkDistractors(o.distractors, catalog);
  spec.model_error_mm = o.model_error_mm;
  spec.trials = o.trials;
  spec.seed = o.seed;
  spec.profile = loadMethodProfile(o.profile, o.config_dir).name;  // unknown profiles fail before any work
  // ... and bad faults; the canonical SPEC is recorded and given to every trial.
  spec.faults = toString(parseFaultSpec(o.faults ? *o.faults : loadGraspConfig(o.config_dir + "/grasp.yaml").faults));
  if (o.method == "both")
    spec.methods = {GraspMethod::NVGG, GraspMethod::VGG};
  else
    spec.methods = {parseGraspMethod(o.method)};
  return spec;
}

fs::path resultsFile(const std::string& arg) {
  const fs::path p(arg);
  return fs::is_directory(p) ? p / "results.json" : p;
}

}  // namespace

int runTrials(const TrialsOptions& o) {
  const ObjectCatalog catalog = loadObjectCatalog(o.config_dir + "/objects.yaml");
  const CampaignSpec spec = campaignSpecOf(o, catalog);
  const auto [shard, shards] = parseShard(o.shard);
  const std::vector<TrialSpec> plan = planTrials(spec, shard, shards);
  const fs::path out(o.out);
  std::error_code ec;
  fs::create_directories(out / "trials", ec);
  if (ec) throw Error(o.out + ": cannot create output folder: " + ec.message());
  const std::string exe = selfExecutable();
  const auto wall0 = Clock::now();
  // Built (or found) once here, so that parallel trials do not all build it.
#if VSGRASP_WITH_SIM
  worldFile(o.config_dir, o.world);  // an unknown world fails before any work
  SimDatabaseOptions dbo;
  dbo.config_dir = o.config_dir;
  dbo.quiet = true;
  dbo.profile = o.profile;
  std::string cache_file;
  bool cached = false;
  if (loadSimConfig(o.config_dir).database_all_objects) {
    int built = 0;
    simulatedDatabaseOfAllObjects(dbo, &built);
    cached = built == 0;
    cache_file = "of all " + std::to_string(catalog.objects.size()) + " objects, " + std::to_string(built) + " built";
  } else {
    simulatedReferenceDatabase(spec.objects.front(), dbo, &cache_file, &cached);
  }
#else
  throw Error("trials: running trials needs a vsgrasp built with VSGRASP_WITH_SIM=ON (merge and report work without)");
  const std::string cache_file;
  const bool cached = false;
#endif
  std::fprintf(stderr,
               "trials: %zu (%d per method and object%s), profile %s, %s world, %d distractor(s), model error %g mm, "
               "%s%s%d job(s); reference database %s (%s)\n",
               plan.size(), o.trials, shards > 1 ? (", shard " + o.shard).c_str() : "", spec.profile.c_str(),
               o.world.c_str(), o.distractors, o.model_error_mm,
               spec.faults.empty() ? "" : ("faults " + spec.faults).c_str(), spec.faults.empty() ? "" : ", ", o.jobs,
               cache_file.c_str(), cached ? "cached" : "built");

  std::vector<TrialRecord> done;
  if (!runPlan(exe, o, spec, plan, out, done)) {
    std::fprintf(stderr, "\ntrials: interrupted after %zu of %zu trials; nothing written to %s/results.json\n",
                 done.size(), plan.size(), o.out.c_str());
    return 130;
  }
  CampaignResults results;
  results.spec = spec;
  results.shard = o.shard;
  results.trials = std::move(done);
  results = mergeCampaignResults({results});  // (method, index) order
  results.shard = o.shard;
  results.wall_s = msSince(wall0) / 1000;
  results.machine = machineDescription();
  results.date = today();
  results.version = VSGRASP_VERSION;
  saveCampaignResults((out / "results.json").string(), results);
  writeReport(results, out);
  if (o.print_summary) printOutcome(results, out, o.json);
  std::fprintf(stderr, "trials: %zu trials in %s wall (%.1f s per trial with %d job(s))\n", results.trials.size(),
               clock(results.wall_s).c_str(), results.wall_s / double(results.trials.size()), o.jobs);
  int crashed = 0;
  for (const TrialRecord& t : results.trials) crashed += t.outcome == Outcome::Error;
  if (crashed > 0) {
    for (const TrialRecord& t : results.trials)
      if (t.outcome == Outcome::Error)
        std::fprintf(stderr, "trials: %s: %s\n", trialDirName(t.spec).c_str(), t.error.c_str());
    std::fprintf(stderr, "trials: %d trial(s) ended in an error (see their output.txt under %s/trials)\n", crashed,
                 o.out.c_str());
    return 1;
  }
  return 0;
}

namespace {

// The summary's --json help of trials, trials merge and report.
constexpr const char* kSummaryJsonHelp = "print the summary as JSON";

struct MergeOptions : CommonOptions {
  std::vector<std::string> dirs;
  std::string out = "vsgrasp_trials";
};

struct ReportOptions : CommonOptions {
  std::string dir;
};

const CommandRegistration kTrialsCommand{
    {"trials", "The paper's experiments: N grasp trials per method, tables and plots", kConfigDir | kJson,
     kSummaryJsonHelp},
    [](CLI::App& cmd) -> CommonOptions* {
      auto o = std::make_shared<TrialsOptions>();
      addMethodOption(cmd, o->method, true);
      addModelErrorOption(cmd, o->model_error_mm);
      cmd.add_option("--trials", o->trials, "trials per method")
          ->check(CLI::Range(1, kMaxTrialsPerMethod))
          ->capture_default_str();
      cmd.add_option("--seed", o->seed, "trial k uses seed + k (placement, arm error, model error)")
          ->capture_default_str();
      cmd.add_option(
             "--object", o->object,
             "object to grasp (configs/objects.yaml), or all: each object in its own trials; default: objects.yaml's "
             "default_object")
          ->capture_default_str();
      cmd.add_option("--distractors", o->distractors,
                     "other objects of the set on the table in every trial (beyond the paper; sim.yaml distractors)")
          ->capture_default_str();
      cmd.add_option(
             "--world", o->world,
             "simulated conditions: paper | harsh (configs/worlds/NAME.yaml: arm error model, judge), or a world file")
          ->capture_default_str();
      cmd.add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
      cmd.add_option("--faults", o->faults, kFaultsHelp);
      cmd.add_option("--out", o->out, "output folder (results.json, report.md, plots, trials/)")->capture_default_str();
      cmd.add_option("--jobs", o->jobs, "trials run in parallel (processes)")
          ->check(CLI::Range(1, 256))
          ->capture_default_str();
      cmd.add_option("--shard", o->shard, "run slice i of n (trial indices k with k mod n = i-1)")
          ->capture_default_str();
      cmd.add_option("--trial-timeout", o->trial_timeout_s, "s (wall) before a trial process is killed")
          ->check(CLI::Range(10.0, 86400.0))
          ->capture_default_str();
      cmd.callback([&cmd, o] {
        if (!cmd.get_subcommands().empty()) return;  // `trials merge` ran
        const int rc = runTrials(*o);
        if (rc != 0) throw CLI::RuntimeError(rc);
      });
      return o.get();
    }};

const CommandRegistration kTrialsMergeCommand{
    {"trials merge", "Combine the results of shards into one campaign", kJson, kSummaryJsonHelp},
    [](CLI::App& cmd) -> CommonOptions* {
      auto o = std::make_shared<MergeOptions>();
      cmd.add_option("dirs", o->dirs, "shard output folders (or their results.json)")->required();
      cmd.add_option("--out", o->out, "folder for the merged results.json, report.md and plots")->capture_default_str();
      cmd.callback([o] {
        std::vector<CampaignResults> parts;
        for (const auto& d : o->dirs) parts.push_back(loadCampaignResults(resultsFile(d).string()));
        CampaignResults merged = mergeCampaignResults(parts);
        std::error_code ec;
        fs::create_directories(o->out, ec);
        if (ec) throw Error(o->out + ": cannot create output folder: " + ec.message());
        saveCampaignResults((fs::path(o->out) / "results.json").string(), merged);
        writeReport(merged, o->out);
        printOutcome(merged, o->out, o->json);
        const auto missing = missingTrials(merged);
        if (!missing.empty()) std::fprintf(stderr, "merge: %zu trial(s) still missing\n", missing.size());
      });
      return o.get();
    }};

const CommandRegistration kReportCommand{
    {"report", "Regenerate a campaign's table (report.md) and plots from its results.json", kJson, kSummaryJsonHelp},
    [](CLI::App& cmd) -> CommonOptions* {
      auto o = std::make_shared<ReportOptions>();
      cmd.add_option("dir", o->dir, "campaign folder (or its results.json)")->required();
      cmd.callback([o] {
        const fs::path file = resultsFile(o->dir);
        const CampaignResults r = loadCampaignResults(file.string());
        writeReport(r, file.parent_path().empty() ? fs::path(".") : file.parent_path());
        printOutcome(r, file.parent_path(), o->json);
      });
      return o.get();
    }};

}  // namespace

}  // namespace vsgrasp::cli
