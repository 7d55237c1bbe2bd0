// The grasp run folder, format "vsgrasp-run" (run_record.h has the layout).
#include "vsgrasp/grasp/run_record.h"

#include <unistd.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <type_traits>

#include "vsgrasp/clouds/atomic_file.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/grasp/run_mcap.h"
#include "vsgrasp/version.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace vsgrasp {

namespace {

constexpr const char* kManifest = "run.json";
constexpr const char* kResult = "result.json";
constexpr const char* kRunLog = "run_log.jsonl";
constexpr const char* kMcap = "run.mcap";

// ---- writing ---------------------------------------------------------------

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json vec(const Eigen::Vector3d& v) { return {num(v.x()), num(v.y()), num(v.z())}; }
json matrix(const Eigen::MatrixXd& m) {  // row-major
  json j = json::array();
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) j.push_back(num(m(r, c)));
  return j;
}

json stepJson(const StepRecord& s) {
  json j;
  j["t"] = num(s.time_s);
  j["phase"] = toString(s.phase);
  j["pan_tilt_rad"] = {num(s.pan_tilt_rad.x()), num(s.pan_tilt_rad.y())};
  if (s.object) j["object"] = vec(*s.object);
  j["object_q"] = num(s.object_q);
  j["object_reliable"] = s.object_reliable;
  j["detections"] = s.detections;
  if (s.gripper) {
    const Eigen::Vector3d sd = s.gripper_cov.diagonal().cwiseMax(0).cwiseSqrt();
    j["gripper"] = vec(*s.gripper), j["gripper_std_m"] = vec(sd);
  }
  if (!s.gripper_cov.isZero(0)) j["gripper_cov_m2"] = matrix(s.gripper_cov);
  j["fingers_seen"] = s.fingers_seen;
  if (!s.gripper_failure.empty()) j["gripper_failure"] = s.gripper_failure;
  j["commanded"] = vec(s.commanded);
  j["estimated"] = vec(s.estimated);
  if (s.true_gripper) j["true_gripper"] = vec(*s.true_gripper);
  if (s.true_object) j["true_object"] = vec(*s.true_object);
  if (s.target) j["target"] = vec(*s.target);
  j["waiting"] = s.waiting;
  j["perception_ms"] = num(s.perception_ms);
  if (!s.frame_fault.empty()) j["frame"] = s.frame_fault;
  if (!s.frame_fault.empty() || s.watchdog_stop) j["last_valid_t"] = num(s.last_valid_frame_s);
  if (s.watchdog_stop) j["watchdog_stop"] = true;
  if (s.workspace_refusals > 0) j["workspace_refusals"] = s.workspace_refusals;
  return j;
}

json summaryJson(const RunRecord& r) {
  const RunSummary& s = r.summary;
  json j;
  j["outcome"] = toString(s.outcome);
  j["success"] = isSuccess(s.outcome);
  j["time_s"] = num(s.time_s);
  j["detect_time_s"] = num(s.detect_time_s);
  j["final_error_mm"] = num(s.final_error_mm);
  j["true_final_error_mm"] = num(s.true_final_error_mm);
  j["object_truth_m"] = vec(s.object_truth_m);
  j["corrections"] = s.corrections;
  if (!s.first_touch.empty()) j["first_touch"] = s.first_touch;
  j["waits"] = s.waits;
  j["unreachable_corrections"] = s.unreachable_corrections;
  j["object"] = r.metadata.object;
  j["method"] = toString(r.metadata.method);
  j["model_error_mm"] = num(r.metadata.model_error_mm);
  j["world"] = r.metadata.world;
  j["profile"] = r.metadata.profile;
  j["model_error_vector_m"] = vec(s.model_error_vector_m);
  j["seed"] = r.metadata.seed;
  j["wall_s"] = num(s.wall_s);
  j["perception_ms_median"] = num(s.perception_ms_median);
  if (!s.compute.empty())
    j["compute"] = {
        {"mode", s.compute}, {"step_ms_median", num(s.compute_ms_median)}, {"step_ms_max", num(s.compute_ms_max)}};
  if (!s.error.empty()) j["error"] = s.error;
  j["faults"] = r.metadata.faults;
  j["workspace_violations"] = s.workspace_violations;
  j["invalid_frames"] = s.invalid_frames;
  j["watchdog_s"] = num(s.watchdog_s);
  if (s.outcome == Outcome::WatchdogStop)
    j["watchdog"] = {{"last_valid_frame_s", num(s.last_valid_frame_s)}, {"stop_s", num(s.watchdog_stop_s)}};
  if (!s.faults_injected.empty()) j["faults_injected"] = s.faults_injected;
  return j;
}

json intrinsicsJson(const PinholeIntrinsics& k) {
  json d = json::array();
  for (double v : k.distortion) d.push_back(num(v));
  return {{"width", k.width},
          {"height", k.height},
          {"fx", num(k.fx)},
          {"fy", num(k.fy)},
          {"cx", num(k.cx)},
          {"cy", num(k.cy)},
          {"distortion_model", k.distortion_model},
          {"distortion", d}};
}

json snapshotJson(const Snapshot& s) {
  json j;
  j["name"] = s.name;
  j["pcd"] = s.name + ".pcd";
  j["time_s"] = num(s.time_s);
  j["stamp_s"] = num(s.frame.stamp_s);
  j["pose_known"] = s.frame.pose_known;
  j["frame_id"] = s.frame.frame_id;
  j["T_base_camera"] = matrix(s.frame.T_base_camera.matrix());
  j["intrinsics"] = intrinsicsJson(s.frame.intrinsics);
  j["opening_m"] = num(s.opening_m);
  if (s.T_base_gripper) j["T_base_gripper"] = matrix(s.T_base_gripper->matrix());
  return j;
}

json manifestJson(const RunRecord& r) {
  const RunMetadata& m = r.metadata;
  json j;
  j["format"] = kRunFormatName;
  j["format_version"] = kRunFormatVersion;
  j["vsgrasp_version"] = m.vsgrasp_version.empty() ? std::string(VSGRASP_VERSION) : m.vsgrasp_version;
  j["object"] = m.object;
  j["method"] = toString(m.method);
  j["seed"] = m.seed;
  j["model_error_mm"] = num(m.model_error_mm);
  j["world"] = m.world;
  j["profile"] = m.profile;
  j["distractors"] = m.distractors;
  j["faults"] = m.faults;
  j["config_dir"] = m.config_dir;
  j["result"] = kResult;
  j["run_log"] = kRunLog;
  j["run_log_steps"] = r.steps.size();  // a run log cut at a line boundary is told
  j["mcap"] = kMcap;
  j["images"] = json::array();
  for (const auto& [name, img] : r.images) j["images"].push_back({{"name", name}, {"file", name + ".png"}});
  j["snapshots"] = json::array();
  for (const Snapshot& s : r.snapshots) j["snapshots"].push_back(snapshotJson(s));
  return j;
}

bool safeName(const std::string& n) {
  if (n.empty() || n[0] == '.') return false;
  for (char c : n)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') return false;
  return true;
}

void checkName(const std::string& name, const std::string& kind, std::set<std::string>& seen) {
  if (!safeName(name))
    throw Error("run record: " + kind + " name '" + name +
                "' cannot be a file name (letters, digits, '_', '-', '.'; not starting with '.')");
  if (!seen.insert(name).second) throw Error("run record: two " + kind + "s named '" + name + "'");
}

void checkNames(const RunRecord& r) {
  std::set<std::string> images, snapshots;
  for (const auto& [name, img] : r.images) checkName(name, "image", images);
  for (const Snapshot& s : r.snapshots) checkName(s.name, "snapshot", snapshots);
}

// Everything but the manifest, then the manifest, into `dir` (an empty folder).
void writeRecordFiles(const RunRecord& r, const fs::path& dir) {
  writeFileAtomically((dir / kResult).string(), summaryJson(r).dump(2) + "\n");
  std::string log;
  for (const StepRecord& s : r.steps) log += stepJson(s).dump() + "\n";
  writeFileAtomically((dir / kRunLog).string(), log);
  for (const auto& [name, img] : r.images) {
    if (img.empty()) throw Error("run record: image '" + name + "' is empty");
    writeImage((dir / (name + ".png")).string(), img);
  }
  for (const Snapshot& s : r.snapshots) {
    validateFrame(s.frame, "run record: snapshot '" + s.name + "'");
    writePcd((dir / (s.name + ".pcd")).string(), *frameToCloud(s.frame));
  }
  writeRunMcap(r, (dir / kMcap).string());
  writeFileAtomically((dir / kManifest).string(), manifestJson(r).dump(2) + "\n");
}

fs::path temporarySibling(const fs::path& folder) {
  static std::atomic<int> counter{0};
  return folder.parent_path() /
         ("." + folder.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
}

fs::path normalisedFolder(const std::string& folder) {
  if (folder.empty()) throw Error("run record: empty folder name");
  fs::path p = fs::path(folder).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();  // "dir/" -> "dir"
  if (p.filename().empty() || p.filename() == "." || p.filename() == "..") p = fs::absolute(p).lexically_normal();
  if (!p.has_parent_path()) p = fs::path(".") / p;
  return p;
}

// The files a previous run's manifest lists (best effort: none when unreadable).
std::set<std::string> previousFiles(const fs::path& manifest) {
  std::set<std::string> files;
  std::ifstream in(manifest);
  const json m = json::parse(in, nullptr, false);
  if (!m.is_object() || m.value("format", json()) != kRunFormatName) return files;
  auto add = [&](const json& j, const char* key) {
    if (j.is_object() && j.contains(key) && j[key].is_string() && safeName(j[key])) files.insert(j[key]);
  };
  add(m, "result"), add(m, "run_log"), add(m, "mcap");
  for (const char* list : {"images", "snapshots"})
    if (m.contains(list) && m[list].is_array())
      for (const json& j : m[list]) add(j, list[0] == 'i' ? "file" : "pcd");
  return files;
}

// Moves the files of `tmp` into the existing folder `dest`, the manifest last;
// the previous run's files that the new one does not overwrite go.
void moveInto(const fs::path& tmp, const fs::path& dest) {
  std::error_code ec;
  std::set<std::string> stale = previousFiles(dest / kManifest);
  stale.insert("snapshots.json");  // the key-frame list of the unversioned format
  for (const auto& e : fs::directory_iterator(tmp)) stale.erase(e.path().filename().string());
  fs::remove(dest / kManifest, ec);
  if (ec) throw Error((dest / kManifest).string() + ": cannot remove the previous run's manifest: " + ec.message());
  for (const auto& e : fs::directory_iterator(tmp)) {
    if (e.path().filename() == kManifest) continue;
    fs::rename(e.path(), dest / e.path().filename(), ec);
    if (ec) throw Error((dest / e.path().filename()).string() + ": cannot move into place: " + ec.message());
  }
  for (const std::string& f : stale) fs::remove(dest / f, ec);
  fs::rename(tmp / kManifest, dest / kManifest, ec);
  if (ec) throw Error((dest / kManifest).string() + ": cannot move into place: " + ec.message());
}

// ---- reading ---------------------------------------------------------------

// A required field of a JSON object; errors name `where` and the key.
const json& field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": expected a JSON object");
  const auto it = j.find(key);
  if (it == j.end()) throw Error(where + ": missing field '" + key + "'");
  return *it;
}

std::string fieldPath(const std::string& where, const char* key) { return where + ": field '" + key + "'"; }

double getDouble(const json& j, const std::string& where) {
  if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!j.is_number()) throw Error(where + ": expected a number");
  return j.get<double>();
}
double dbl(const json& j, const char* key, const std::string& where) {
  return getDouble(field(j, key, where), fieldPath(where, key));
}
// A whole number that fits T: get<T>() casts whatever is there (a float of 1e62
// into an integer is undefined, 2^32 + 5 into an int is cut to 5).
template <class T>
T wholeNumber(const json& v, const std::string& where) {
  if (!v.is_number_integer()) throw Error(where + ": must be a whole number, got " + v.dump().substr(0, 40));
  const bool fits = v.is_number_unsigned()
                        ? v.get<std::uint64_t>() <= std::uint64_t(std::numeric_limits<T>::max())
                        : std::is_signed_v<T> && v.get<std::int64_t>() >= std::int64_t(std::numeric_limits<T>::min()) &&
                              (v.get<std::int64_t>() < 0 ||
                               std::uint64_t(v.get<std::int64_t>()) <= std::uint64_t(std::numeric_limits<T>::max()));
  if (!fits) throw Error(where + ": " + v.dump() + " is out of range");
  return v.is_number_unsigned() ? T(v.get<std::uint64_t>()) : T(v.get<std::int64_t>());
}
template <class T>
T value(const json& j, const char* key, const std::string& where) {
  const json& v = field(j, key, where);
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    return wholeNumber<T>(v, fieldPath(where, key));
  } else {
    try {
      return v.get<T>();
    } catch (const json::exception& e) {
      throw Error(fieldPath(where, key) + ": " + e.what());
    }
  }
}
Eigen::MatrixXd numbers(const json& j, int rows, int cols, const std::string& where) {
  if (!j.is_array() || int(j.size()) != rows * cols)
    throw Error(where + ": expected " + std::to_string(rows * cols) + " numbers");
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows * cols; ++i) m(i / cols, i % cols) = getDouble(j[i], where);
  return m;
}
Eigen::Vector3d vec3(const json& j, const char* key, const std::string& where) {
  return numbers(field(j, key, where), 3, 1, fieldPath(where, key));
}
Eigen::Isometry3d pose(const json& j, const char* key, const std::string& where) {
  Eigen::Isometry3d T;
  T.matrix() = numbers(field(j, key, where), 4, 4, fieldPath(where, key) + " (4x4 row-major pose)");
  return T;
}
template <class Parse>
auto parsed(const json& j, const char* key, const std::string& where, Parse parse) {
  const std::string s = value<std::string>(j, key, where);
  try {
    return parse(s);
  } catch (const Error& e) {
    throw Error(fieldPath(where, key) + ": " + e.what());
  }
}

Phase parsePhase(const std::string& s) {
  for (Phase p : {Phase::Detect, Phase::Approach, Phase::Close, Phase::Lift, Phase::Done})
    if (s == toString(p)) return p;
  throw Error("unknown phase '" + s + "'");
}

json readJsonFile(const fs::path& file, const std::string& listed_in) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": missing or unreadable" + listed_in);
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw Error(file.string() + ": not valid JSON (corrupt or truncated): " + e.what());
  }
}

// A file name listed in the manifest: plain names only, so a manifest cannot point elsewhere.
fs::path listedFile(const fs::path& dir, const json& j, const char* key, const std::string& where) {
  const std::string name = value<std::string>(j, key, where);
  if (!safeName(name)) throw Error(fieldPath(where, key) + ": '" + name + "' is not a file name in the run folder");
  return dir / name;
}

std::string legacyHint(const fs::path& dir) {
  for (const char* f : {"snapshots.json", kRunLog, kResult})
    if (fs::exists(dir / f))
      return ": " + dir.string() + " is a grasp run folder of the unversioned format older vsgrasp versions wrote (" +
             f + " without a run.json manifest); this vsgrasp reads format " + kRunFormatName + " version " +
             std::to_string(kRunFormatVersion) + " only: rerun `vsgrasp grasp` to get one";
  return ": not a grasp run folder (no " + std::string(kRunFormatName) + " manifest)";
}

void checkFormat(const json& m, const std::string& where) {
  if (!m.is_object()) throw Error(where + ": expected a JSON object (a " + kRunFormatName + " manifest)");
  const auto f = m.find("format");
  if (f == m.end() || !f->is_string() || *f != kRunFormatName)
    throw Error(where + ": format " + (f == m.end() ? std::string("missing") : "'" + f->dump() + "'") +
                ", not a grasp run record (expected \"" + kRunFormatName + "\")");
  const auto v = m.find("format_version");
  if (v == m.end() || !v->is_number_integer())
    throw Error(where + ": format_version missing or not an integer (this vsgrasp reads " + kRunFormatName +
                " version " + std::to_string(kRunFormatVersion) + ")");
  const long long found = v->get<long long>();
  if (found != kRunFormatVersion)
    throw Error(where + ": " + kRunFormatName + " format version " + std::to_string(found) + " (written by vsgrasp " +
                (m.contains("vsgrasp_version") && m["vsgrasp_version"].is_string()
                     ? m["vsgrasp_version"].get<std::string>()
                     : "?") +
                ") is " + (found > kRunFormatVersion ? "newer" : "older") + " than this vsgrasp " + VSGRASP_VERSION +
                " reads: supported version " + std::to_string(kRunFormatVersion) + " only");
}

RunMetadata metadataFrom(const json& m, const std::string& where) {
  RunMetadata r;
  r.vsgrasp_version = value<std::string>(m, "vsgrasp_version", where);
  r.object = value<std::string>(m, "object", where);
  r.method = parsed(m, "method", where, parseGraspMethod);
  r.seed = value<std::uint64_t>(m, "seed", where);
  r.model_error_mm = dbl(m, "model_error_mm", where);
  // Optional within format 1: records from before worlds existed were made in the harsh world.
  if (m.is_object() && m.contains("world")) r.world = value<std::string>(m, "world", where);
  // ... and before profiles, with the vsgrasp method.
  if (m.is_object() && m.contains("profile")) r.profile = value<std::string>(m, "profile", where);
  if (m.is_object() && m.contains("distractors"))
    r.distractors = value<std::vector<std::string>>(m, "distractors", where);
  // ... and before fault injection, without faults.
  if (m.is_object() && m.contains("faults")) r.faults = value<std::string>(m, "faults", where);
  r.config_dir = value<std::string>(m, "config_dir", where);
  return r;
}

RunSummary summaryFrom(const json& j, const std::string& where) {
  RunSummary s;
  s.outcome = parsed(j, "outcome", where, parseOutcome);
  s.error = j.is_object() && j.contains("error") ? value<std::string>(j, "error", where) : "";
  s.time_s = dbl(j, "time_s", where);
  s.detect_time_s = dbl(j, "detect_time_s", where);
  s.final_error_mm = dbl(j, "final_error_mm", where);
  s.true_final_error_mm = dbl(j, "true_final_error_mm", where);
  s.object_truth_m = vec3(j, "object_truth_m", where);
  s.model_error_vector_m = vec3(j, "model_error_vector_m", where);
  s.corrections = value<int>(j, "corrections", where);
  s.waits = value<int>(j, "waits", where);
  s.unreachable_corrections = value<int>(j, "unreachable_corrections", where);
  s.first_touch = j.contains("first_touch") ? value<std::string>(j, "first_touch", where) : "";
  s.wall_s = dbl(j, "wall_s", where);
  s.perception_ms_median = dbl(j, "perception_ms_median", where);
  if (j.contains("compute")) {  // added within version 1 (time in the simulated world)
    const std::string w = fieldPath(where, "compute");
    s.compute = value<std::string>(j["compute"], "mode", w);
    if (s.compute != "free" && s.compute != "measured")
      throw Error(w + ".mode: '" + s.compute + "', expected free or measured");
    s.compute_ms_median = dbl(j["compute"], "step_ms_median", w);
    s.compute_ms_max = dbl(j["compute"], "step_ms_max", w);
  }
  // Added within version 1 (fault injection): absent in older records, read as none.
  if (j.contains("workspace_violations")) s.workspace_violations = value<int>(j, "workspace_violations", where);
  if (j.contains("invalid_frames")) s.invalid_frames = value<int>(j, "invalid_frames", where);
  if (j.contains("watchdog_s")) s.watchdog_s = dbl(j, "watchdog_s", where);
  if (j.contains("watchdog")) {
    const std::string w = fieldPath(where, "watchdog");
    s.last_valid_frame_s = dbl(j["watchdog"], "last_valid_frame_s", w);
    s.watchdog_stop_s = dbl(j["watchdog"], "stop_s", w);
  }
  if (j.contains("faults_injected")) {
    const json& f = j["faults_injected"];
    const std::string w = fieldPath(where, "faults_injected");
    if (!f.is_object()) throw Error(w + ": expected an object of counts");
    for (const auto& [name, n] : f.items()) s.faults_injected[name] = wholeNumber<int>(n, fieldPath(w, name.c_str()));
  }
  return s;
}

StepRecord stepFrom(const json& j, const std::string& where) {
  StepRecord s;
  s.time_s = dbl(j, "t", where);
  s.phase = parsed(j, "phase", where, parsePhase);
  // Added within version 1: older v1 logs lack it (read as zero).
  if (j.contains("pan_tilt_rad")) s.pan_tilt_rad = numbers(j["pan_tilt_rad"], 2, 1, fieldPath(where, "pan_tilt_rad"));
  if (j.contains("object")) s.object = vec3(j, "object", where);
  s.object_q = dbl(j, "object_q", where);
  s.object_reliable = value<bool>(j, "object_reliable", where);
  s.detections = value<int>(j, "detections", where);
  if (j.contains("gripper")) s.gripper = vec3(j, "gripper", where);
  if (j.contains("gripper_cov_m2"))
    s.gripper_cov = numbers(j["gripper_cov_m2"], 3, 3, fieldPath(where, "gripper_cov_m2"));
  s.fingers_seen = value<int>(j, "fingers_seen", where);
  if (j.contains("gripper_failure")) s.gripper_failure = value<std::string>(j, "gripper_failure", where);
  s.commanded = vec3(j, "commanded", where);
  // Added within version 1: older v1 logs lack them (estimated read as zero).
  if (j.contains("estimated")) s.estimated = vec3(j, "estimated", where);
  if (j.contains("true_gripper")) s.true_gripper = vec3(j, "true_gripper", where);
  if (j.contains("true_object")) s.true_object = vec3(j, "true_object", where);
  if (j.contains("target")) s.target = vec3(j, "target", where);
  s.waiting = value<bool>(j, "waiting", where);
  s.perception_ms = dbl(j, "perception_ms", where);
  // Added within version 1 (fault injection): absent means a valid frame, no stop, no refusal.
  if (j.contains("frame")) s.frame_fault = value<std::string>(j, "frame", where);
  s.last_valid_frame_s = j.contains("last_valid_t") ? dbl(j, "last_valid_t", where) : s.time_s;
  if (j.contains("watchdog_stop")) s.watchdog_stop = value<bool>(j, "watchdog_stop", where);
  if (j.contains("workspace_refusals")) s.workspace_refusals = value<int>(j, "workspace_refusals", where);
  return s;
}

std::vector<StepRecord> readRunLog(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": missing or unreadable (the run log listed in run.json)");
  std::vector<StepRecord> steps;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    const std::string where = file.string() + ":" + std::to_string(++n);
    if (line.empty()) continue;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception&) {
      throw Error(where + ": not a JSON object (corrupt or truncated run log)");
    }
    steps.push_back(stepFrom(j, where));
  }
  return steps;
}

PinholeIntrinsics intrinsicsFrom(const json& j, const std::string& where) {
  PinholeIntrinsics k;
  k.width = value<int>(j, "width", where), k.height = value<int>(j, "height", where);
  k.fx = dbl(j, "fx", where), k.fy = dbl(j, "fy", where), k.cx = dbl(j, "cx", where), k.cy = dbl(j, "cy", where);
  k.distortion_model = value<std::string>(j, "distortion_model", where);
  const json& d = field(j, "distortion", where);
  if (!d.is_array()) throw Error(fieldPath(where, "distortion") + ": expected an array of numbers");
  for (const json& v : d) k.distortion.push_back(getDouble(v, fieldPath(where, "distortion")));
  return k;
}

Snapshot snapshotFrom(const json& j, const fs::path& dir, const std::string& where) {
  Snapshot s;
  s.name = value<std::string>(j, "name", where);
  s.time_s = dbl(j, "time_s", where);
  s.opening_m = dbl(j, "opening_m", where);
  if (j.contains("T_base_gripper")) s.T_base_gripper = pose(j, "T_base_gripper", where);
  const PinholeIntrinsics k = intrinsicsFrom(field(j, "intrinsics", where), fieldPath(where, "intrinsics"));
  const std::string pcd = listedFile(dir, j, "pcd", where).string();
  s.frame = cloudToFrame(*readOrganizedPcd(pcd).cloud, k, pcd + " (" + where + ")");
  s.frame.stamp_s = dbl(j, "stamp_s", where);
  s.frame.pose_known = value<bool>(j, "pose_known", where);
  s.frame.frame_id = value<std::string>(j, "frame_id", where);
  s.frame.T_base_camera = pose(j, "T_base_camera", where);
  return s;
}

template <class Each>
void forEachListed(const json& m, const char* key, const std::string& where, Each each) {
  const json& list = field(m, key, where);
  if (!list.is_array()) throw Error(fieldPath(where, key) + ": expected an array");
  for (std::size_t i = 0; i < list.size(); ++i) each(list[i], where + ": " + key + "[" + std::to_string(i) + "]");
}

}  // namespace

RunRecordWriter::RunRecordWriter(RunMetadata metadata) {
  record_.metadata = std::move(metadata);
  if (record_.metadata.vsgrasp_version.empty()) record_.metadata.vsgrasp_version = VSGRASP_VERSION;
}

void RunRecordWriter::addStep(const StepRecord& s) { record_.steps.push_back(s); }

void RunRecordWriter::addImage(const std::string& name, const cv::Mat& image) {
  std::set<std::string> none;
  checkName(name, "image", none);
  for (auto& [n, img] : record_.images)
    if (n == name) return void(img = image.clone());
  record_.images.emplace_back(name, image.clone());
}

void RunRecordWriter::addSnapshot(const Snapshot& s) {
  std::set<std::string> none;
  checkName(s.name, "snapshot", none);
  Snapshot copy = s;
  copy.frame.color = s.frame.color.clone(), copy.frame.depth = s.frame.depth.clone();
  for (Snapshot& k : record_.snapshots)
    if (k.name == s.name) return void(k = std::move(copy));
  record_.snapshots.push_back(std::move(copy));
}

void RunRecordWriter::save(const std::string& folder) const { saveRunRecord(record_, folder); }

void checkRunFolderWritable(const std::string& folder) {
  const fs::path dest = normalisedFolder(folder);
  std::error_code ec;
  if (fs::exists(dest, ec) && !fs::is_directory(dest, ec))
    throw Error(folder + ": cannot write a run folder there: it exists and is not a folder");
  fs::create_directories(dest.parent_path(), ec);
  if (ec)
    throw Error(folder + ": cannot create the parent folder " + dest.parent_path().string() + ": " + ec.message());
  const fs::path probe = temporarySibling(dest);
  if (!fs::create_directory(probe, ec) || ec)
    throw Error(folder + ": cannot write in " + dest.parent_path().string() + ": " +
                (ec ? ec.message() : std::string("exists")));
  fs::remove(probe, ec);
}

void saveRunRecord(const RunRecord& r, const std::string& folder) {
  const fs::path dest = normalisedFolder(folder);
  checkNames(r);
  std::error_code ec;
  if (fs::exists(dest, ec) && !fs::is_directory(dest, ec))
    throw Error(folder + ": cannot save the run record: it exists and is not a folder");
  fs::create_directories(dest.parent_path(), ec);
  if (ec)
    throw Error(folder + ": cannot save the run record: cannot create " + dest.parent_path().string() + ": " +
                ec.message());
  const fs::path tmp = temporarySibling(dest);
  if (!fs::create_directory(tmp, ec) || ec)
    throw Error(folder + ": cannot save the run record: cannot create " + tmp.string() + ": " +
                (ec ? ec.message() : std::string("exists")));
  try {
    writeRecordFiles(r, tmp);
    if (fs::is_directory(dest, ec)) {
      moveInto(tmp, dest);
      fs::remove(tmp, ec);
    } else {
      fs::rename(tmp, dest, ec);
      if (ec) throw Error("cannot rename " + tmp.string() + " to " + dest.string() + ": " + ec.message());
    }
  } catch (const std::exception& e) {
    fs::remove_all(tmp, ec);
    throw Error(folder + ": cannot save the run record: " + e.what());
  }
}

RunRecord loadRunRecord(const std::string& folder, const RunLoadOptions& o) {
  const fs::path dir(folder);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(folder + ": no such run folder");
  const fs::path manifest = dir / kManifest;
  if (!fs::exists(manifest, ec)) throw Error(manifest.string() + ": missing" + legacyHint(dir));
  const std::string where = manifest.string();
  const json m = readJsonFile(manifest, "");
  checkFormat(m, where);
  RunRecord r;
  r.metadata = metadataFrom(m, where);
  const fs::path result = listedFile(dir, m, "result", where);
  r.summary = summaryFrom(readJsonFile(result, " (the result listed in run.json)"), result.string());
  if (o.steps) {
    const fs::path log = listedFile(dir, m, "run_log", where);
    r.steps = readRunLog(log);
    const auto listed = value<std::size_t>(m, "run_log_steps", where);
    if (r.steps.size() != listed)
      throw Error(log.string() + ": " + std::to_string(r.steps.size()) + " steps, " + where + " says " +
                  std::to_string(listed) + " (truncated or not this run's log)");
  }
  if (o.images)
    forEachListed(m, "images", where, [&](const json& j, const std::string& w) {
      r.images.emplace_back(value<std::string>(j, "name", w), readImageFile(listedFile(dir, j, "file", w).string()));
    });
  if (o.snapshots)
    forEachListed(m, "snapshots", where,
                  [&](const json& j, const std::string& w) { r.snapshots.push_back(snapshotFrom(j, dir, w)); });
  return r;
}

bool looksLikeRunFolder(const std::string& folder) {
  const fs::path dir(folder);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return false;
  for (const char* f : {kManifest, "snapshots.json", kRunLog, kResult})
    if (fs::exists(dir / f, ec)) return true;
  return false;
}

}  // namespace vsgrasp
