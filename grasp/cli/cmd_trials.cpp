// `vsgrasp trials`: the paper's experiments — N grasp trials per method on
// fresh placements, run as `vsgrasp grasp` child processes (J at a time),
// then results.json, the paper's table (report.md) and plots.
// `vsgrasp trials merge DIR...` combines shards; `vsgrasp report DIR`
// regenerates the table and plots from results.json.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include "commands.h"
#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/crash_handler.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/grasp/campaign.h"
#include "vsgrasp/grasp/fault_injection.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/grasp/run_record.h"
#if VSGRASP_WITH_SIM
#include "vsgrasp/sim/sim_trial.h"
#endif
#include "vsgrasp/version.h"

extern char** environ;

namespace fs = std::filesystem;

namespace vsgrasp::cli {

std::string selfExecutable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find this executable (/proc/self/exe): " + ec.message());
  return p.string();
}

namespace {

std::atomic<bool> g_interrupted{false};
void onSignal(int) { g_interrupted = true; }

struct TrialsOptions {
  std::string method = "both", object = "water_bottle", world = "harsh", out = "vsgrasp_trials", shard = "1/1";
  std::string config_dir = defaultConfigDir();
  std::string profile = kDefaultProfile;
  double model_error_mm = 0, trial_timeout_s = 900;
  int trials = 50, jobs = 1, distractors = 0;
  std::uint64_t seed = 1;
  std::optional<std::string> faults;  // unset: grasp.yaml's
  bool json = false;
};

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
TrialRecord readTrial(const TrialSpec& spec, const fs::path& dir, int exit_code, double wall_s, const std::string& why) {
  TrialRecord t;
  t.spec = spec;
  t.wall_s = wall_s;
  if (!why.empty() || !fs::exists(dir / "run.json")) {
    t.outcome = Outcome::Error;
    t.error = !why.empty() ? why : "trial process exited with " + std::to_string(exit_code) +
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
  } catch (const Error& e) {  // names the file: unreadable, foreign or other version
    t.outcome = Outcome::Error;
    t.error = std::string("unreadable trial record: ") + e.what();
  }
  return t;
}

struct Running {
  TrialSpec spec;
  fs::path dir;
  Clock::time_point start;
  bool killed = false;
};

pid_t spawnTrial(const std::string& exe, const TrialsOptions& o, const CampaignSpec& c, const TrialSpec& t,
                 const fs::path& dir) {
  fs::create_directories(dir);
  fs::remove(dir / "run.json");  // a stale record must not pass for this run's
  fs::remove(dir / "result.json");
  fs::remove(dir / "crash.txt");
  std::vector<std::string> args = {exe,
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
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string log = (dir / "output.txt").string();
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addclose(&fa, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw Error("cannot start a trial process (" + exe + "): " + std::strerror(rc));
  return pid;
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
                   clock(elapsed).c_str(), clock(eta).c_str(), toString(t.spec.method),
                   (unsigned long long)t.spec.seed, toString(t.outcome));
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
    std::printf("%s\n", summaryJson(r).dump().c_str());
    return;
  }
  std::printf("%s\nwrote %s/{results.json, report.md, convergence_time.png, outcomes.png}\n", markdownReport(r).c_str(),
              dir.string().c_str());
}

// Runs the plan's trials as child processes, --jobs at a time, into `done`;
// false when interrupted (the children are killed).
bool runPlan(const std::string& exe, const TrialsOptions& o, const CampaignSpec& c, const std::vector<TrialSpec>& plan,
             const fs::path& out, std::vector<TrialRecord>& done) {
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::deque<TrialSpec> pending(plan.begin(), plan.end());
  std::map<pid_t, Running> running;
  Progress progress(int(plan.size()), isatty(STDERR_FILENO) && !o.json);
  while (!pending.empty() || !running.empty()) {
    if (g_interrupted) {
      for (auto& [pid, r] : running) kill(pid, SIGKILL);
      for (auto& [pid, r] : running) waitpid(pid, nullptr, 0);
      return false;
    }
    while (!pending.empty() && int(running.size()) < o.jobs) {
      const TrialSpec t = pending.front();
      pending.pop_front();
      const fs::path dir = out / "trials" / trialDirName(t);
      const pid_t pid = spawnTrial(exe, o, c, t, dir);
      running[pid] = {t, dir, Clock::now()};
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const Running r = running[pid];
      running.erase(pid);
      const double wall = msSince(r.start) / 1000;
      std::string why;
      if (r.killed)
        why = "trial took longer than --trial-timeout " + std::to_string(int(o.trial_timeout_s)) + " s (wall); killed";
      else if (WIFSIGNALED(status))
        why = crashedTrialReason(WTERMSIG(status), r.dir);
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      done.push_back(readTrial(r.spec, r.dir, code, wall, why));
      progress.finished(done.back(), int(done.size()));
      continue;
    }
    for (auto& [p, r] : running)
      if (!r.killed && msSince(r.start) / 1000 > o.trial_timeout_s) kill(p, SIGKILL), r.killed = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

// The campaign the options describe; unknown objects and bad distractor counts fail here.
CampaignSpec campaignSpecOf(const TrialsOptions& o, const ObjectCatalog& catalog) {
  CampaignSpec spec;
  if (o.object == "all") {
    spec.objects.clear();
    for (const ObjectSpec& s : catalog.objects) spec.objects.push_back(s.name);
  } else {
    spec.objects = {catalog.find(o.object).name};  // unknown names fail before any work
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
  std::fprintf(stderr, "trials: %zu (%d per method and object%s), profile %s, %s world, %d distractor(s), model error %g mm, %s%s%d job(s); reference database %s (%s)\n",
               plan.size(), o.trials, shards > 1 ? (", shard " + o.shard).c_str() : "", spec.profile.c_str(), o.world.c_str(), o.distractors, o.model_error_mm,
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
  printOutcome(results, out, o.json);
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

fs::path resultsFile(const std::string& arg) {
  const fs::path p(arg);
  return fs::is_directory(p) ? p / "results.json" : p;
}

}  // namespace

void addTrialsCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("trials", "The paper's experiments: N grasp trials per method, tables and plots");
  auto o = std::make_shared<TrialsOptions>();
  cmd->add_option("--method", o->method, "nvgg, vgg or both")->check(CLI::IsMember({"nvgg", "vgg", "both"}))->capture_default_str();
  cmd->add_option("--model-error", o->model_error_mm, "mm, random vector added to the camera-arm transform of the model")
      ->check(CLI::Range(0.0, 500.0))
      ->capture_default_str();
  cmd->add_option("--trials", o->trials, "trials per method")->check(CLI::Range(1, kMaxTrialsPerMethod))->capture_default_str();
  cmd->add_option("--seed", o->seed, "trial k uses seed + k (placement, arm error, model error)")->capture_default_str();
  cmd->add_option("--object", o->object, "object to grasp (configs/objects.yaml), or all: each object in its own trials")
      ->capture_default_str();
  cmd->add_option("--distractors", o->distractors,
                  "other objects of the set on the table in every trial (beyond the paper; sim.yaml distractors)")
      ->capture_default_str();
  cmd->add_option("--world", o->world,
                  "simulated conditions: paper | harsh (configs/worlds/NAME.yaml: arm error model, judge), or a world file")
      ->capture_default_str();
  cmd->add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
  cmd->add_option("--faults", o->faults, kFaultsHelp);
  cmd->add_option("--out", o->out, "output folder (results.json, report.md, plots, trials/)")->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "trials run in parallel (processes)")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->add_option("--shard", o->shard, "run slice i of n (trial indices k with k mod n = i-1)")->capture_default_str();
  cmd->add_option("--trial-timeout", o->trial_timeout_s, "s (wall) before a trial process is killed")
      ->check(CLI::Range(10.0, 86400.0))
      ->capture_default_str();
  cmd->add_option("--config-dir", o->config_dir, "folder of the YAML configs")->capture_default_str();
  cmd->add_flag("--json", o->json, "print the summary as JSON");

  auto* merge = cmd->add_subcommand("merge", "Combine the results of shards into one campaign");
  auto dirs = std::make_shared<std::vector<std::string>>();
  auto merge_out = std::make_shared<std::string>("vsgrasp_trials");
  auto merge_json = std::make_shared<bool>(false);
  merge->add_option("dirs", *dirs, "shard output folders (or their results.json)")->required();
  merge->add_option("--out", *merge_out, "folder for the merged results.json, report.md and plots")->capture_default_str();
  merge->add_flag("--json", *merge_json, "print the summary as JSON");
  merge->callback([dirs, merge_out, merge_json] {
    std::vector<CampaignResults> parts;
    for (const auto& d : *dirs) parts.push_back(loadCampaignResults(resultsFile(d).string()));
    CampaignResults merged = mergeCampaignResults(parts);
    std::error_code ec;
    fs::create_directories(*merge_out, ec);
    if (ec) throw Error(*merge_out + ": cannot create output folder: " + ec.message());
    saveCampaignResults((fs::path(*merge_out) / "results.json").string(), merged);
    writeReport(merged, *merge_out);
    printOutcome(merged, *merge_out, *merge_json);
    const auto missing = missingTrials(merged);
    if (!missing.empty()) std::fprintf(stderr, "merge: %zu trial(s) still missing\n", missing.size());
  });
  cmd->callback([merge, o] {
    if (merge->parsed()) return;
    const int rc = runTrials(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

void addReportCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "Regenerate a campaign's table (report.md) and plots from its results.json");
  auto dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("dir", *dir, "campaign folder (or its results.json)")->required();
  cmd->add_flag("--json", *json, "print the summary as JSON");
  cmd->callback([dir, json] {
    const fs::path file = resultsFile(*dir);
    const CampaignResults r = loadCampaignResults(file.string());
    writeReport(r, file.parent_path().empty() ? fs::path(".") : file.parent_path());
    printOutcome(r, file.parent_path(), *json);
  });
}

}  // namespace vsgrasp::cli
