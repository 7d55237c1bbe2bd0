#include "vsgrasp/experiments/campaign.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"

namespace vsgrasp {

namespace {

template <typename T>
T field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw Error(where + ": missing field '" + key + "'");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(where + ": field '" + std::string(key) + "' has the wrong type");
  }
}

// An integer field in [lo, hi]: nlohmann's get<int>() would cut 4294967346 to 50
// and get<uint64_t>() turn -1 into 2^64 - 1 without a word.
std::int64_t integerField(const nlohmann::json& j, const char* key, const std::string& where, std::int64_t lo,
                          std::int64_t hi) {
  if (!j.is_object() || !j.contains(key)) throw Error(where + ": missing field '" + key + "'");
  const nlohmann::json& v = j.at(key);
  const bool in_range = v.is_number_unsigned()  ? v.get<std::uint64_t>() <= std::uint64_t(hi)
                        : v.is_number_integer() ? v.get<std::int64_t>() >= lo && v.get<std::int64_t>() <= hi
                                                : false;
  if (!v.is_number_integer()) throw Error(where + ": field '" + std::string(key) + "' must be a whole number");
  if (!in_range)
    throw Error(where + ": " + std::string(key) + " " + v.dump() + " outside " + std::to_string(lo) + ".." +
                std::to_string(hi));
  return v.get<std::int64_t>();
}

// j.value(key, "") throws nlohmann's type_error when the field is not a string.
std::string optionalText(const nlohmann::json& j, const char* key, const std::string& where) {
  return j.contains(key) ? field<std::string>(j, key, where) : std::string();
}

std::uint64_t seedField(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw Error(where + ": missing field '" + key + "'");
  if (!j.at(key).is_number_unsigned() && !(j.at(key).is_number_integer() && j.at(key).get<std::int64_t>() >= 0))
    throw Error(where + ": field '" + std::string(key) + "' must be a whole number >= 0");
  return j.at(key).get<std::uint64_t>();
}

template <typename T>
void requireUnique(const std::vector<T>& v, const std::string& where, const char* key) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (std::find(v.begin(), v.begin() + std::ptrdiff_t(i), v[i]) != v.begin() + std::ptrdiff_t(i))
      throw Error(where + ": field '" + key + "' names an entry twice");
}

using TrialKey = std::tuple<std::string, int, int>;  // (object, method, index)
TrialKey keyOf(const TrialSpec& s) { return {s.object, int(s.method), s.index}; }

bool sameSpec(const CampaignSpec& a, const CampaignSpec& b) {
  return a.objects == b.objects && a.distractors == b.distractors && a.world == b.world && a.profile == b.profile &&
         a.faults == b.faults && a.methods == b.methods && a.model_error_mm == b.model_error_mm &&
         a.trials == b.trials && a.seed == b.seed;
}

std::string describe(const CampaignSpec& c) {
  std::ostringstream s;
  for (const std::string& o : c.objects) s << o << ", ";
  s << "profile " << c.profile << ", world " << c.world << ", " << c.distractors << " distractors, ";
  if (!c.faults.empty()) s << "faults " << c.faults << ", ";
  s << "model error " << c.model_error_mm << " mm, " << c.trials << " trials from seed " << c.seed << ", methods";
  for (GraspMethod m : c.methods) s << " " << toString(m);
  return s.str();
}

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string upper(const char* s) {
  std::string u(s);
  for (char& c : u) c = char(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

std::string capitalised(const char* s) {
  std::string u(s);
  if (!u.empty()) u[0] = char(std::toupper(static_cast<unsigned char>(u[0])));
  return u;
}

std::string percent(int count, int total) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f %%", total > 0 ? 100.0 * count / total : 0.0);
  return b;
}

}  // namespace

namespace {

bool anyOutcome(const CampaignResults& r, Outcome o) {
  return std::any_of(r.trials.begin(), r.trials.end(), [o](const TrialRecord& t) { return t.outcome == o; });
}

// The failures, in the tables' order; the watchdog's stops only when there are any (a
// campaign without faults has none, and its tables stay as they were).
std::vector<Outcome> failureOutcomes(const CampaignResults& r) {
  std::vector<Outcome> f = {Outcome::ObjectNotDetected, Outcome::GripperLost, Outcome::GraspingFailed,
                            Outcome::LiftingFailed, Outcome::Error};
  if (anyOutcome(r, Outcome::WatchdogStop)) f.push_back(Outcome::WatchdogStop);
  return f;
}

// With faults (or refused commands): the workspace's refusals and the watchdog's stops.
std::string safetyLine(const CampaignResults& r) {
  int refused = 0, refusing = 0, stops = 0;
  for (const TrialRecord& t : r.trials)
    refused += t.workspace_violations, refusing += t.workspace_violations > 0,
        stops += t.outcome == Outcome::WatchdogStop;
  if (r.spec.faults.empty() && refused == 0) return "";
  std::ostringstream s;
  s << "\nSafety: " << refused << " pose command(s) refused as outside the workspace (in " << refusing
    << " trial(s)), none sent to the arm; " << stops << " trial(s) stopped by the watchdog (no valid frame).\n";
  return s.str();
}

// A row per object and method: trials, success and each failure.
std::string byObjectTable(const CampaignResults& r) {
  std::ostringstream s;
  const std::vector<Outcome> failures = failureOutcomes(r);
  s << "\nBy object:\n\n| object | method | trials | success |";
  for (Outcome o : failures) s << " " << toString(o) << " |";
  s << "\n|---|---|---|---|";
  for (std::size_t i = 0; i < failures.size(); ++i) s << "---|";
  s << "\n";
  for (const std::string& o : r.spec.objects)
    for (GraspMethod m : r.spec.methods) {
      const MethodSummary x = summarize(r, m, o);
      s << "| " << o << " | " << upper(toString(m)) << " | " << x.trials << " | " << x.successes << " ("
        << percent(x.successes, x.trials) << ") |";
      for (Outcome f : failures) s << " " << x.counts[int(f)] << " |";
      s << "\n";
    }
  return s.str();
}

}  // namespace

void checkDistractors(int n, const ObjectCatalog& catalog) {
  const int most = int(catalog.objects.size()) - 1;
  if (n < 0 || n > most)
    throw Error("--distractors " + std::to_string(n) + ": must be in 0.." + std::to_string(most) +
                " (the other objects of configs/objects.yaml)");
}

std::vector<TrialSpec> planTrials(const CampaignSpec& c, int shard, int shard_count) {
  if (shard_count < 1 || shard < 0 || shard >= shard_count)
    throw Error("shard " + std::to_string(shard + 1) + "/" + std::to_string(shard_count) +
                " is out of range (expected i/n with 1 <= i <= n)");
  if (c.trials < 1) throw Error("campaign: trials must be at least 1");
  if (c.methods.empty()) throw Error("campaign: no method");
  std::vector<TrialSpec> out;
  if (c.objects.empty()) throw Error("campaign: no object");
  for (int k = shard; k < c.trials; k += shard_count)
    for (const std::string& o : c.objects)
      for (GraspMethod m : c.methods) out.push_back({k, c.seed + std::uint64_t(k), m, o});
  return out;
}

nlohmann::json toJson(const CampaignResults& r) {
  nlohmann::json j;
  j["format"] = "vsgrasp-campaign-1";
  j["object"] = r.spec.objects.size() == 1 ? r.spec.objects.front() : "all";
  j["objects"] = r.spec.objects;
  j["profile"] = r.spec.profile;
  j["world"] = r.spec.world;
  j["distractors"] = r.spec.distractors;
  if (!r.spec.faults.empty()) j["faults"] = r.spec.faults;
  j["methods"] = nlohmann::json::array();
  for (GraspMethod m : r.spec.methods) j["methods"].push_back(toString(m));
  j["model_error_mm"] = r.spec.model_error_mm;
  j["trials_per_method"] = r.spec.trials;
  j["seed"] = r.spec.seed;
  j["shard"] = r.shard;
  j["wall_s"] = r.wall_s;
  j["machine"] = r.machine;
  j["date"] = r.date;
  j["version"] = r.version;
  j["trials"] = nlohmann::json::array();
  for (const TrialRecord& t : r.trials) {
    nlohmann::json x;
    x["index"] = t.spec.index;
    x["seed"] = t.spec.seed;
    x["method"] = toString(t.spec.method);
    x["object"] = t.spec.object;
    x["model_error_mm"] = r.spec.model_error_mm;
    x["outcome"] = toString(t.outcome);
    x["success"] = isSuccess(t.outcome);
    x["time_s"] = t.time_s;
    x["detect_time_s"] = t.detect_time_s;
    x["final_error_mm"] = t.final_error_mm;
    x["true_final_error_mm"] = t.true_final_error_mm;
    x["corrections"] = t.corrections;
    x["waits"] = t.waits;
    x["wall_s"] = t.wall_s;
    if (!t.error.empty()) x["error"] = t.error;
    if (t.compute_ms_median >= 0) x["compute_ms_median"] = t.compute_ms_median;
    if (t.workspace_violations > 0 || !r.spec.faults.empty()) x["workspace_violations"] = t.workspace_violations;
    j["trials"].push_back(x);
  }
  return j;
}

namespace {

TrialRecord trialFromJson(const nlohmann::json& x, const std::string& where, const CampaignSpec& spec) {
  TrialRecord t;
  t.spec.index = int(integerField(x, "index", where, 0, spec.trials - 1));
  t.spec.seed = seedField(x, "seed", where);
  try {
    t.spec.method = parseGraspMethod(field<std::string>(x, "method", where));
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
  t.spec.object = x.contains("object") ? field<std::string>(x, "object", where) : spec.objects.front();
  if (std::find(spec.objects.begin(), spec.objects.end(), t.spec.object) == spec.objects.end())
    throw Error(where + ": object '" + t.spec.object + "' is not one of the campaign's");
  if (std::find(spec.methods.begin(), spec.methods.end(), t.spec.method) == spec.methods.end())
    throw Error(where + ": method " + toString(t.spec.method) + " is not one of the campaign's");
  try {
    t.outcome = parseOutcome(field<std::string>(x, "outcome", where));
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
  t.time_s = field<double>(x, "time_s", where);
  t.detect_time_s = field<double>(x, "detect_time_s", where);
  t.final_error_mm = field<double>(x, "final_error_mm", where);
  t.true_final_error_mm = field<double>(x, "true_final_error_mm", where);
  t.corrections = int(integerField(x, "corrections", where, 0, std::numeric_limits<int>::max()));
  t.waits = int(integerField(x, "waits", where, 0, std::numeric_limits<int>::max()));
  t.wall_s = field<double>(x, "wall_s", where);
  t.error = optionalText(x, "error", where);
  if (x.contains("compute_ms_median")) t.compute_ms_median = field<double>(x, "compute_ms_median", where);
  // Added with fault injection: absent in older files (none refused).
  t.workspace_violations = x.contains("workspace_violations")
                               ? int(integerField(x, "workspace_violations", where, 0, std::numeric_limits<int>::max()))
                               : 0;
  return t;
}

// The spec's fields (all but the trials).
CampaignSpec campaignSpecFromJson(const nlohmann::json& j, const std::string& source) {
  CampaignSpec c;
  // Files from before per-object campaigns name one object.
  c.objects = j.contains("objects") ? field<std::vector<std::string>>(j, "objects", source)
                                    : std::vector<std::string>{field<std::string>(j, "object", source)};
  if (c.objects.empty()) throw Error(source + ": field 'objects' is empty");
  requireUnique(c.objects, source, "objects");
  c.distractors = j.contains("distractors") ? int(integerField(j, "distractors", source, 0, 1000)) : 0;
  // Results written before worlds existed were all measured in today's harsh world.
  c.world = j.contains("world") ? field<std::string>(j, "world", source) : "harsh";
  // Results from before method profiles were all of our method.
  c.profile = j.contains("profile") ? field<std::string>(j, "profile", source) : std::string("vsgrasp");
  // ... and before fault injection, without faults.
  c.faults = optionalText(j, "faults", source);
  c.methods.clear();
  for (const auto& m : field<std::vector<std::string>>(j, "methods", source)) {
    try {
      c.methods.push_back(parseGraspMethod(m));
    } catch (const Error& e) {
      throw Error(source + ": methods: " + e.what());
    }
  }
  requireUnique(c.methods, source, "methods");
  c.model_error_mm = field<double>(j, "model_error_mm", source);
  if (c.methods.empty()) throw Error(source + ": empty campaign (no methods)");
  // As `vsgrasp trials --trials` allows: a count from the file sizes the plan
  // (planTrials, missingTrials), so it is bounded.
  c.trials = int(integerField(j, "trials_per_method", source, 1, kMaxTrialsPerMethod));
  if (std::uint64_t(c.trials) * c.methods.size() * c.objects.size() > kMaxCampaignTrials)
    throw Error(source + ": trials_per_method x methods x objects = " + std::to_string(c.trials) + " x " +
                std::to_string(c.methods.size()) + " x " + std::to_string(c.objects.size()) + " is over " +
                std::to_string(kMaxCampaignTrials) + " trials");
  c.seed = seedField(j, "seed", source);
  return c;
}

}  // namespace

CampaignResults campaignFromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object() || !j.contains("format") || j["format"] != "vsgrasp-campaign-1")
    throw Error(source + ": not a vsgrasp campaign results file (format vsgrasp-campaign-1)");
  CampaignResults r;
  r.spec = campaignSpecFromJson(j, source);
  r.shard = field<std::string>(j, "shard", source);
  r.wall_s = field<double>(j, "wall_s", source);
  r.machine = optionalText(j, "machine", source);
  r.date = optionalText(j, "date", source);
  r.version = optionalText(j, "version", source);
  const auto& trials = j.contains("trials") ? j["trials"] : nlohmann::json();
  if (!trials.is_array()) throw Error(source + ": missing field 'trials' (an array)");
  std::set<TrialKey> seen;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const std::string where = source + ": trials[" + std::to_string(i) + "]";
    TrialRecord t = trialFromJson(trials[i], where, r.spec);
    if (!seen.insert(keyOf(t.spec)).second)
      throw Error(where + ": trial " + std::to_string(t.spec.index) + " (" + t.spec.object + ", " +
                  toString(t.spec.method) + ") appears twice");
    r.trials.push_back(std::move(t));
  }
  return r;
}

CampaignResults loadCampaignResults(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open campaign results");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);  // to the end of the file: `in >> j` left trailing bytes unread
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  return campaignFromJson(j, path);
}

void saveCampaignResults(const std::string& path, const CampaignResults& r) {
  writeFileAtomically(path, toJson(r).dump(2) + "\n");
}

CampaignResults mergeCampaignResults(const std::vector<CampaignResults>& parts) {
  if (parts.empty()) throw Error("merge: no campaign results given");
  CampaignResults out = parts.front();
  out.trials.clear();
  out.shard = parts.size() == 1 ? parts.front().shard : "merged";
  out.wall_s = 0;
  std::map<std::tuple<int, int, int>, TrialRecord> seen;  // (object, method, index)
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const CampaignResults& r = parts[p];
    if (!sameSpec(r.spec, out.spec))
      throw Error("merge: part " + std::to_string(p + 1) + " (" + describe(r.spec) +
                  ") is not of the same campaign as part 1 (" + describe(out.spec) + ")");
    out.wall_s = std::max(out.wall_s, r.wall_s);  // shards run side by side
    for (const TrialRecord& t : r.trials) {
      const int object =
          int(std::find(out.spec.objects.begin(), out.spec.objects.end(), t.spec.object) - out.spec.objects.begin());
      const auto key = std::make_tuple(object, int(t.spec.method), t.spec.index);
      if (!seen.emplace(key, t).second)
        throw Error("merge: trial " + std::to_string(t.spec.index) + " (" + t.spec.object + ", " +
                    toString(t.spec.method) + ", seed " + std::to_string(t.spec.seed) +
                    ") appears twice (shards overlap)");
    }
  }
  for (auto& [key, t] : seen) out.trials.push_back(t);
  return out;
}

std::vector<TrialSpec> missingTrials(const CampaignResults& r) {
  std::set<TrialKey> have;
  for (const TrialRecord& t : r.trials) have.insert(keyOf(t.spec));
  std::vector<TrialSpec> out;
  for (const TrialSpec& s : planTrials(r.spec))
    if (!have.count(keyOf(s))) out.push_back(s);
  return out;
}

std::size_t missingTrialCount(const CampaignResults& r) {
  std::set<TrialKey> have;  // of the plan: other trials are not counted
  for (const TrialRecord& t : r.trials)
    if (t.spec.index >= 0 && t.spec.index < r.spec.trials &&
        std::find(r.spec.objects.begin(), r.spec.objects.end(), t.spec.object) != r.spec.objects.end() &&
        std::find(r.spec.methods.begin(), r.spec.methods.end(), t.spec.method) != r.spec.methods.end())
      have.insert(keyOf(t.spec));
  const std::size_t planned = std::size_t(std::max(r.spec.trials, 0)) * r.spec.methods.size() * r.spec.objects.size();
  return planned - have.size();
}

MethodSummary summarize(const CampaignResults& r, GraspMethod m, const std::string& object) {
  MethodSummary s;
  std::vector<double> detect, err;
  int within2 = 0, over4 = 0;
  for (const TrialRecord& t : r.trials) {
    if (t.spec.method != m || (!object.empty() && t.spec.object != object)) continue;
    ++s.trials;
    ++s.counts[int(t.outcome)];
    if (t.detect_time_s >= 0) {
      detect.push_back(t.detect_time_s);
      within2 += t.detect_time_s <= 2.0;
      over4 += t.detect_time_s > 4.0;
    }
    if (t.true_final_error_mm >= 0) err.push_back(t.true_final_error_mm);
  }
  s.successes = s.counts[int(Outcome::ObjectTouched)] + s.counts[int(Outcome::ObjectNotTouched)];
  if (s.trials > 0) {
    s.success_rate = double(s.successes) / s.trials;
    s.not_touched_rate = double(s.counts[int(Outcome::ObjectNotTouched)]) / s.trials;
    s.detected_within_2s_rate = double(within2) / s.trials;
    s.detected_over_4s_rate = double(over4) / s.trials;
  }
  s.median_detect_time_s = median(detect);
  s.median_true_final_error_mm = median(err);
  return s;
}

nlohmann::json summaryJson(const CampaignResults& r) {
  nlohmann::json j;
  j["methods"] = nlohmann::json::object();
  for (GraspMethod m : r.spec.methods) {
    const MethodSummary s = summarize(r, m);
    nlohmann::json x;
    x["trials"] = s.trials;
    x["success_rate"] = s.success_rate;
    x["not_touched_rate"] = s.not_touched_rate;
    x["detected_within_2s_rate"] = s.detected_within_2s_rate;
    x["median_detect_time_s"] = s.median_detect_time_s;
    x["median_true_final_error_mm"] = s.median_true_final_error_mm;
    x["outcomes"] = nlohmann::json::object();
    for (int i = 0; i < kOutcomes; ++i) x["outcomes"][toString(Outcome(i))] = s.counts[i];
    j["methods"][toString(m)] = x;
  }
  j["objects"] = r.spec.objects;
  j["profile"] = r.spec.profile;
  j["world"] = r.spec.world;
  j["distractors"] = r.spec.distractors;
  j["model_error_mm"] = r.spec.model_error_mm;
  j["wall_s"] = r.wall_s;
  if (r.spec.objects.size() > 1) {
    j["by_object"] = nlohmann::json::object();
    for (const std::string& o : r.spec.objects)
      for (GraspMethod m : r.spec.methods) {
        const MethodSummary s = summarize(r, m, o);
        j["by_object"][o][toString(m)] = {
            {"trials", s.trials}, {"successes", s.successes}, {"success_rate", s.success_rate}};
      }
  }
  return j;
}

std::string markdownReport(const CampaignResults& r) {
  std::ostringstream s;
  char title[256];
  if (r.spec.model_error_mm > 0)
    std::snprintf(title, sizeof title, "Grasping results by method with %g mm error in the model",
                  r.spec.model_error_mm);
  else
    std::snprintf(title, sizeof title, "Grasping results by method");
  s << "## " << title << "\n\n";
  s << (r.spec.objects.size() > 1 ? "Objects: " : "Object: ");
  for (std::size_t i = 0; i < r.spec.objects.size(); ++i) s << (i ? ", " : "") << r.spec.objects[i];
  s << "; method profile " << r.spec.profile << "; world: " << r.spec.world;
  if (r.spec.distractors > 0) s << "; " << r.spec.distractors << " distractor(s) on the table";
  if (!r.spec.faults.empty()) s << "; faults injected: `" << r.spec.faults << "`";
  s << "; " << r.spec.trials << " trials per method" << (r.spec.objects.size() > 1 ? " and object" : "") << ", seeds "
    << r.spec.seed << "–" << r.spec.seed + std::uint64_t(r.spec.trials) - 1
    << " (the same placements for every method)";
  if (!r.date.empty() || !r.machine.empty()) s << "; measured " << r.date << " on " << r.machine;
  s << ".\n\n";
  std::vector<MethodSummary> sums;  // one per method, in the campaign's order
  for (GraspMethod m : r.spec.methods) sums.push_back(summarize(r, m));
  s << "| | Result | Count | Frequency |\n|---|---|---|---|\n";
  const Outcome successes[] = {Outcome::ObjectNotTouched, Outcome::ObjectTouched};
  const std::vector<Outcome> failures = failureOutcomes(r);
  for (std::size_t mi = 0; mi < sums.size(); ++mi) {
    const GraspMethod m = r.spec.methods[mi];
    const MethodSummary& x = sums[mi];
    const std::string name = "**" + upper(toString(m)) + "**";
    s << "| " << name << " | **Success** | **" << x.successes << "** | **" << percent(x.successes, x.trials)
      << "** |\n";
    for (Outcome o : successes)
      if (x.counts[int(o)] > 0)
        s << "| | *" << capitalised(toString(o)) << "* | " << x.counts[int(o)] << " | "
          << percent(x.counts[int(o)], x.trials) << " |\n";
    const int failed = x.trials - x.successes;
    if (failed > 0) {
      s << "| | **Failure** | **" << failed << "** | **" << percent(failed, x.trials) << "** |\n";
      for (Outcome o : failures)
        if (x.counts[int(o)] > 0)
          s << "| | *" << capitalised(toString(o)) << "* | " << x.counts[int(o)] << " | "
            << percent(x.counts[int(o)], x.trials) << " |\n";
    }
  }
  s << "\nObject-position convergence (the filter's Q reliable), of all trials:\n\n";
  s << "| method | within 2 s | over 4 s | median |\n|---|---|---|---|\n";
  for (std::size_t mi = 0; mi < sums.size(); ++mi) {
    const GraspMethod m = r.spec.methods[mi];
    const MethodSummary& x = sums[mi];
    char med[32] = "–", b[160];
    if (x.median_detect_time_s >= 0) std::snprintf(med, sizeof med, "%.2f s", x.median_detect_time_s);
    std::snprintf(b, sizeof b, "| %s | %.0f %% | %.0f %% | %s |\n", upper(toString(m)).c_str(),
                  100 * x.detected_within_2s_rate, 100 * x.detected_over_4s_rate, med);
    s << b;
  }
  s << "\nTrue horizontal offset at closing of the grasp centre from where the plan puts it for the real object "
       "(median):";
  for (std::size_t mi = 0; mi < sums.size(); ++mi) {
    const GraspMethod m = r.spec.methods[mi];
    const MethodSummary& x = sums[mi];
    char b[96];
    if (x.median_true_final_error_mm >= 0)
      std::snprintf(b, sizeof b, " %s %.1f mm;", upper(toString(m)).c_str(), x.median_true_final_error_mm);
    else
      std::snprintf(b, sizeof b, " %s –;", upper(toString(m)).c_str());
    s << b;
  }
  s << "\n";
  s << safetyLine(r);
  if (r.spec.objects.size() > 1) s << byObjectTable(r);
  const std::size_t missing = missingTrialCount(r);
  if (missing > 0) {
    s << "\n**Incomplete**: " << missing << " of "
      << std::size_t(r.spec.trials) * r.spec.methods.size() * r.spec.objects.size() << " trials missing (shard "
      << r.shard << "; merge the other shards with `vsgrasp trials merge`).\n";
  }
  return s.str();
}

namespace {

const cv::Scalar kMethodColour[] = {cv::Scalar(40, 140, 255), cv::Scalar(200, 110, 30)};  // NVGG orange, VGG blue (BGR)

void text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.45, int thickness = 1,
          const cv::Scalar& colour = cv::Scalar(0, 0, 0)) {
  cv::putText(img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

void centredText(cv::Mat& img, const std::string& s, int x, int y, double scale = 0.45) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
  text(img, s, cv::Point(x - sz.width / 2, y), scale);
}

// Axes, y ticks (0..y_max) and the legend; returns the plot rectangle.
cv::Rect axes(cv::Mat& img, const std::string& title, const std::string& y_label, double y_max, int y_ticks,
              const CampaignSpec& spec) {
  const cv::Rect plot(70, 50, img.cols - 100, img.rows - 120);
  int base = 0;
  const int title_w = cv::getTextSize(title, cv::FONT_HERSHEY_SIMPLEX, 0.6, 1, &base).width;
  text(img, title, cv::Point((img.cols - title_w) / 2, 28), 0.6, 1);
  cv::line(img, plot.tl(), cv::Point(plot.x, plot.br().y), cv::Scalar(0, 0, 0), 1);
  cv::line(img, cv::Point(plot.x, plot.br().y), plot.br(), cv::Scalar(0, 0, 0), 1);
  for (int i = 0; i <= y_ticks; ++i) {
    const double v = y_max * i / y_ticks;
    const int y = plot.br().y - int(std::lround(plot.height * double(i) / y_ticks));
    cv::line(img, cv::Point(plot.x - 4, y), cv::Point(plot.x, y), cv::Scalar(0, 0, 0), 1);
    if (i > 0) cv::line(img, cv::Point(plot.x + 1, y), cv::Point(plot.br().x, y), cv::Scalar(225, 225, 225), 1);
    char b[32];
    std::snprintf(b, sizeof b, "%g", std::round(v * 10) / 10);
    text(img, b, cv::Point(plot.x - 40, y + 5), 0.4);
  }
  text(img, y_label, cv::Point(8, plot.y - 10), 0.4);
  int lx = plot.br().x - 150;
  for (std::size_t i = 0; i < spec.methods.size(); ++i) {
    const int ly = plot.y + 10 + int(i) * 20;
    cv::rectangle(img, cv::Rect(lx, ly - 10, 14, 12), kMethodColour[int(spec.methods[i])], cv::FILLED);
    text(img, upper(toString(spec.methods[i])), cv::Point(lx + 20, ly), 0.45);
  }
  return plot;
}

}  // namespace

void writeCampaignPlots(const CampaignResults& r, const std::string& dir) {
  const int nm = int(r.spec.methods.size());
  {  // Histogram of convergence time, 1 s bins, as the paper's figure.
    double t_max = 0;
    for (const TrialRecord& t : r.trials) t_max = std::max(t_max, t.detect_time_s);
    const int bins = int(std::clamp(std::ceil(t_max), 5.0, 31.0));  // clamped as a double: t_max may be 1e300
    std::vector<std::vector<int>> count(nm, std::vector<int>(bins, 0));
    int y_max = 1;
    for (const TrialRecord& t : r.trials) {
      if (t.detect_time_s < 0) continue;
      const int mi =
          int(std::find(r.spec.methods.begin(), r.spec.methods.end(), t.spec.method) - r.spec.methods.begin());
      const int b = int(std::min(double(bins - 1), t.detect_time_s));
      y_max = std::max(y_max, ++count[mi][b]);
    }
    cv::Mat img(420, 760, CV_8UC3, cv::Scalar(255, 255, 255));
    const int ticks = std::min(y_max, 5);
    const double y_top = std::ceil(double(y_max) / ticks) * ticks;
    const cv::Rect plot = axes(img, "Histogram of convergence time", "trials", y_top, ticks, r.spec);
    const double bw = double(plot.width) / bins;
    for (int b = 0; b < bins; ++b) {
      for (int mi = 0; mi < nm; ++mi) {
        const int h = int(std::lround(plot.height * count[mi][b] / y_top));
        const int x0 = plot.x + int(b * bw + bw * 0.1 + mi * bw * 0.8 / nm);
        const int x1 = plot.x + int(b * bw + bw * 0.1 + (mi + 1) * bw * 0.8 / nm) - 1;
        if (h > 0)
          cv::rectangle(img, cv::Point(x0, plot.br().y - h), cv::Point(x1, plot.br().y - 1),
                        kMethodColour[int(r.spec.methods[mi])], cv::FILLED);
      }
      if (bins <= 12 || b % 2 == 0) centredText(img, std::to_string(b), plot.x + int(b * bw), plot.br().y + 18, 0.4);
    }
    centredText(img, std::to_string(bins), plot.br().x, plot.br().y + 18, 0.4);
    centredText(img, "time until the object position is reliable [s]", plot.x + plot.width / 2, plot.br().y + 45);
    writeImage(dir + "/convergence_time.png", img);
  }
  {  // Outcome frequencies per method.
    const Outcome order[] = {Outcome::ObjectNotTouched,
                             Outcome::ObjectTouched,
                             Outcome::ObjectNotDetected,
                             Outcome::GripperLost,
                             Outcome::GraspingFailed,
                             Outcome::LiftingFailed,
                             Outcome::Error,
                             Outcome::WatchdogStop};
    const char* label[] = {"not touched",  "touched",     "not detected", "gripper lost",
                           "grasp failed", "lift failed", "error",        "watchdog"};
    const int groups = anyOutcome(r, Outcome::WatchdogStop) ? 8 : 7;  // the watchdog's group only when it stopped any
    cv::Mat img(420, groups == 7 ? 860 : 960, CV_8UC3, cv::Scalar(255, 255, 255));
    const cv::Rect plot = axes(img, "Grasp outcomes by method", "frequency [%]", 100, 5, r.spec);
    std::vector<MethodSummary> sums;
    for (GraspMethod m : r.spec.methods) sums.push_back(summarize(r, m));
    const double gw = double(plot.width) / groups;
    for (int g = 0; g < groups; ++g) {
      for (int mi = 0; mi < nm; ++mi) {
        const MethodSummary& s = sums[mi];
        const double f = s.trials > 0 ? double(s.counts[int(order[g])]) / s.trials : 0;
        const int h = int(std::lround(plot.height * f));
        const int x0 = plot.x + int(g * gw + gw * 0.15 + mi * gw * 0.7 / nm);
        const int x1 = plot.x + int(g * gw + gw * 0.15 + (mi + 1) * gw * 0.7 / nm) - 1;
        if (h > 0)
          cv::rectangle(img, cv::Point(x0, plot.br().y - h), cv::Point(x1, plot.br().y - 1),
                        kMethodColour[int(r.spec.methods[mi])], cv::FILLED);
      }
      centredText(img, label[g], plot.x + int((g + 0.5) * gw), plot.br().y + 18, 0.42);
    }
    writeImage(dir + "/outcomes.png", img);
  }
}

}  // namespace vsgrasp
